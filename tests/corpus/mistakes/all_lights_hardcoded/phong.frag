#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
const vec3 LIGHT_C = vec3(1.0);
const vec3 PL_POS = vec3(1.5, 2.0, 1.5);
const vec3 PL_C = vec3(4.0);

out vec4 fragColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 L = normalize(vec3(1.0, 1.0, 1.0));
    vec3 R = reflect(-L, N);
    vec3 color = k_a * ambient_color;
    color += k_d * max(dot(N, L), 0.0) * LIGHT_C;
    color += k_s * pow(max(dot(R, V), 0.0), shininess) * LIGHT_C;
    vec3 Lp = normalize(PL_POS - v_position);
    float d = distance(PL_POS, v_position);
    vec3 Cp = PL_C / (d * d);
    vec3 Rp = reflect(-Lp, N);
    color += k_d * max(dot(N, Lp), 0.0) * Cp;
    color += k_s * pow(max(dot(Rp, V), 0.0), shininess) * Cp;
    fragColor = vec4(color, 1.0);
}
