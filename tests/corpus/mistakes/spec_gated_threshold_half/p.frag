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

vec3 light(vec3 N, vec3 L, vec3 V, vec3 C) {
    float nl = max(dot(N, L), 0.0);
    float spec = nl > 0.5 ? pow(max(dot(reflect(-L, N), V), 0.0), shininess) : 0.0;
    return (nl * k_d + spec * k_s) * C;
}
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 c = k_a * ambient_color + light(N, normalize(light_dir), V, light_color);
    vec3 toP = point_light_pos - v_position;
    c += light(N, normalize(toP), V, point_light_color) / dot(toP, toP);
    fragColor = vec4(c, 1.0);
}