#version 330 core
in vec4 worldPos;
in vec4 worldNormal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
uniform vec3 point_light_pos;
uniform vec3 point_light_color;

out vec4 color;
void main() {
    vec3 N = normalize(worldNormal.xyz);
    vec3 P = worldPos.xyz;
    vec3 V = normalize(camera_pos - P);
    vec3 R = reflect(-light_dir, N);
    vec3 c = k_a * ambient_color + k_d * max(dot(N, light_dir), 0.0) * light_color
           + k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    vec3 Lp = point_light_pos - P;
    float d2 = dot(Lp, Lp);
    Lp = normalize(Lp);
    c += (k_d * max(dot(N, Lp), 0.0) + k_s * pow(max(dot(reflect(-Lp, N), V), 0.0), shininess)) * point_light_color / d2;
    color = vec4(c, 1.0);
}
