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
    vec3 c = k_a * ambient_color + k_d * max(dot(N, normalize(light_dir)), 0.0) * light_color;
    vec3 toP = point_light_pos - v_position;
    c += k_d * max(dot(N, normalize(toP)), 0.0) * point_light_color / dot(toP, toP);
    fragColor = vec4(c, 1.0);
}