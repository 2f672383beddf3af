#version 330 core
in vec3 v_position;
in vec3 v_normal;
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
out vec4 fragColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 L = normalize(light_dir);
    vec3 R = reflect(-L, N);
    vec3 c = k_a * ambient_color;
    c += k_d * max(dot(N, L), 0.0001) * light_color;
    c += k_s * pow(max(dot(R, V), 1e-6), shininess) * light_color;
    vec3 toP = point_light_pos - v_position; float d = length(toP); vec3 Lp = toP / d;
    vec3 Rp = reflect(-Lp, N);
    c += (k_d * max(dot(N, Lp), 0.0001) + k_s * pow(max(dot(Rp, V), 1e-6), shininess)) * point_light_color / (d * d);
    fragColor = vec4(c, 1.0);
}