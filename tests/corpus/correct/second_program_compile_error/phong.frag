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

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 L = normalize(light_dir);
    vec3 R = reflect(-L, N);
    vec3 color = k_a * ambient_color;
    color += k_d * max(dot(N, L), 0.0) * light_color;
    color += k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    vec3 Lp = normalize(point_light_pos - v_position);
    float d = distance(point_light_pos, v_position);
    vec3 Cp = point_light_color / (d * d);
    vec3 Rp = reflect(-Lp, N);
    color += k_d * max(dot(N, Lp), 0.0) * Cp;
    color += k_s * pow(max(dot(Rp, V), 0.0), shininess) * Cp;
    fragColor = vec4(color, 1.0);
}
