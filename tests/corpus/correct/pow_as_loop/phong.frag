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

float powi(float x, float n) {
    float r = 1.0;
    for (int i = 0; i < int(n); i++) r *= x;
    return r;
}
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 color = k_a * ambient_color + k_d * max(dot(N, light_dir), 0.0) * light_color
               + k_s * powi(max(dot(R, V), 0.0), shininess) * light_color;
    vec3 Lp = normalize(point_light_pos - v_position);
    float d = distance(point_light_pos, v_position);
    color += (k_d * max(dot(N, Lp), 0.0) + k_s * powi(max(dot(reflect(-Lp, N), V), 0.0), shininess)) * point_light_color / (d * d);
    fragColor = vec4(color, 1.0);
}
