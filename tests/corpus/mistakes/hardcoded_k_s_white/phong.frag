#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform float shininess;

out vec4 frag_color;

const vec3 k_s = vec3(1.0);   // "white highlights"

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 color = k_a * ambient_color
               + (k_d * max(dot(N, light_dir), 0.0) + k_s * pow(max(dot(R, V), 0.0), shininess)) * light_color;
    frag_color = vec4(color, 1.0);
}
