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

vec3 light(vec3 N, vec3 L, vec3 V, vec3 C) {
    float NdotL = dot(N, L);
    vec3 H = normalize(L + V);
    float spec = step(0.0, NdotL) * pow(max(dot(N, H), 0.0), shininess);
    return (k_d * max(NdotL, 0.0) + k_s * spec) * C;
}

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 color = k_a * ambient_color + light(N, light_dir, V, light_color);
    float d = length(point_light_pos - v_position);
    vec3 Lp = normalize(point_light_pos - v_position);
    color += light(N, Lp, V, point_light_color / pow(d, 2.0));
    frag_color = vec4(color, 1.0);
}
