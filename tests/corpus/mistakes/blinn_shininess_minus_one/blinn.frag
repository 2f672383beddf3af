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

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 H = normalize(light_dir + V);
    float exponent = max(shininess - 1.0, 1.0);
    vec3 color = k_a * ambient_color
               + (k_d * max(dot(N, light_dir), 0.0) + k_s * pow(max(dot(N, H), 0.0), exponent)) * light_color;
    frag_color = vec4(color, 1.0);
}
