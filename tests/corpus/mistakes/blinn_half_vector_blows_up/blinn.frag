#version 330 core
// One program: Blinn-Phong for the directional light, but the half vector is never normalised.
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
    vec3 L = normalize(light_dir);
    vec3 V = normalize(camera_pos - v_position);
    vec3 H = L + V;                            // |H| reaches 2: N.H up to 2, 2^32 = 4e9
    vec3 color = k_a * ambient_color;
    color += k_d * max(dot(N, L), 0.0) * light_color;
    color += k_s * pow(max(dot(N, H), 0.0), shininess) * light_color;
    frag_color = vec4(color, 1.0);
}
