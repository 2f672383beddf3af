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

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 H = light_dir + V;
    float highlight = pow(max(dot(N, H), 0.0), shininess);   // no k_s, no normalize
    vec3 c = k_a * ambient_color + k_d * max(dot(N, light_dir), 0.0) * light_color;
    c += highlight * light_color;
    frag_color = vec4(c, 1.0);
}
