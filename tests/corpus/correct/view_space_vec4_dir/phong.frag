#version 330 core
in vec3 eyePos;
in vec3 eyeNormal;
uniform mat4 matView;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
uniform vec3 point_light_pos;
uniform vec3 point_light_color;
out vec4 fragColor;
vec3 phong(vec3 N, vec3 L, vec3 V, vec3 C) {
    vec3 R = reflect(-L, N);
    return (k_d * max(dot(N, L), 0.0) + k_s * pow(max(dot(R, V), 0.0), shininess)) * C;
}
void main() {
    vec3 N = normalize(eyeNormal);
    vec3 V = normalize(-eyePos);
    vec3 L = normalize((matView * vec4(light_dir, 0.0)).xyz);
    vec3 lp = vec3(matView * vec4(point_light_pos, 1.0));
    float d = distance(lp, eyePos);
    vec3 c = k_a * ambient_color + phong(N, L, V, light_color) + phong(N, (lp - eyePos) / d, V, point_light_color / (d * d));
    fragColor = vec4(c, 1.0);
}
