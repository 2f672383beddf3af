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

float wrapDiffuse(vec3 n, vec3 l) {
    return max((dot(n, l) + 0.1) / 1.1, 0.0);
}

void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(camera_pos - v_position);
    vec3 r = reflect(-light_dir, n);
    vec3 c = k_a * ambient_color
           + k_d * wrapDiffuse(n, light_dir) * light_color
           + k_s * pow(max(dot(r, v), 0.0), shininess) * light_color;
    frag_color = vec4(c, 1.0);
}
