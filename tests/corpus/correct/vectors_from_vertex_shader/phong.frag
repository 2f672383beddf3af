#version 330 core
in vec3 v_normal;
in vec3 v_toCamera;
in vec3 v_toPoint;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
uniform vec3 point_light_color;
out vec4 fragColor;
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(v_toCamera);
    vec3 c = k_a * ambient_color;
    c += (k_d * max(dot(N, light_dir), 0.0) + k_s * pow(max(dot(reflect(-light_dir, N), V), 0.0), shininess)) * light_color;
    float d2 = dot(v_toPoint, v_toPoint);
    vec3 Lp = normalize(v_toPoint);
    c += (k_d * max(dot(N, Lp), 0.0) + k_s * pow(max(dot(reflect(-Lp, N), V), 0.0), shininess)) * point_light_color / d2;
    fragColor = vec4(c, 1.0);
}
