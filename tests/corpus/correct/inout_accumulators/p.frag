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

void accumulate(inout vec3 diff, inout vec3 spec, vec3 N, vec3 L, vec3 V, vec3 C) {
    diff += max(dot(N, L), 0.0) * C;
    spec += pow(max(dot(reflect(-L, N), V), 0.0), shininess) * C;
}
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 diff = vec3(0.0), spec = vec3(0.0);
    accumulate(diff, spec, N, normalize(light_dir), V, light_color);
    float d = distance(v_position, point_light_pos);
    accumulate(diff, spec, N, normalize(point_light_pos - v_position), V, point_light_color * (1.0 / (d * d)));
    fragColor = vec4(k_a * ambient_color + k_d * diff + k_s * spec, 1.0);
}