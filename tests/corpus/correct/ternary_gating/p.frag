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
    float nl = dot(N, L);
    float diff = nl > 0.0 ? nl : 0.0;
    float rv = dot(reflect(-L, N), V);
    float spec = nl > 0.0 ? (rv > 0.0 ? pow(rv, shininess) : 0.0) : 0.0;
    return (k_d * diff + k_s * spec) * C;
}
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 c = k_a * ambient_color + light(N, normalize(light_dir), V, light_color);
    float d = distance(point_light_pos, v_position);
    c += light(N, normalize(point_light_pos - v_position), V, point_light_color / (d * d));
    fragColor = vec4(c, 1.0);
}