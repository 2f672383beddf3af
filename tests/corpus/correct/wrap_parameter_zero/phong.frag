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

// Wrap lighting, switched off: with WRAP = 0 this is the handout's max(N.L, 0).
const float WRAP = 0.0;

float diffuseTerm(vec3 n, vec3 l) {
    return max((dot(n, l) + WRAP) / (1.0 + WRAP), 0.0);
}

vec3 shade(vec3 n, vec3 l, vec3 v, vec3 c) {
    vec3 h = normalize(l + v);
    return (k_d * diffuseTerm(n, l) + k_s * pow(max(dot(n, h), 0.0), shininess)) * c;
}

void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(camera_pos - v_position);
    vec3 c = k_a * ambient_color + shade(n, light_dir, v, light_color);
    vec3 p = point_light_pos - v_position;
    float d2 = dot(p, p);
    c += shade(n, p * inversesqrt(d2), v, point_light_color / d2);
    frag_color = vec4(c, 1.0);
}
