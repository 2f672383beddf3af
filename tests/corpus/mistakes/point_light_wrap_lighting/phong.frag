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

const float WRAP = 0.1;   // soften the terminator of the point light

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 color = k_a * ambient_color;
    vec3 R = reflect(-light_dir, N);
    color += (k_d * max(dot(N, light_dir), 0.0) + k_s * pow(max(dot(R, V), 0.0), shininess)) * light_color;

    vec3 toLight = point_light_pos - v_position;
    float d = length(toLight);
    vec3 L = toLight / d;
    float wrapped = max((dot(N, L) + WRAP) / (1.0 + WRAP), 0.0);
    vec3 Rp = reflect(-L, N);
    color += (k_d * wrapped + k_s * pow(max(dot(Rp, V), 0.0), shininess)) * point_light_color / (d * d);
    frag_color = vec4(color, 1.0);
}
