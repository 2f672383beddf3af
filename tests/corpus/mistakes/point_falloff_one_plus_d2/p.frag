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
vec3 lobe(vec3 N, vec3 L, vec3 V) { return vec3(pow(max(dot(reflect(-L, N), V), 0.0), shininess)); }

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 L = normalize(light_dir);
    vec3 c = k_a * ambient_color + (k_d * max(dot(N, L), 0.0) + k_s * lobe(N, L, V)) * light_color;
    vec3 toP = point_light_pos - v_position;
    float d = length(toP);
    vec3 Lp = toP / d;
    c += (k_d * max(dot(N, Lp), 0.0) + k_s * lobe(N, Lp, V)) * point_light_color / (1.0 + d * d);
    fragColor = vec4(c, 1.0);
}
