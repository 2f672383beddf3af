#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 k_d;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 spot_pos;
uniform vec3 spot_dir;
uniform vec3 spot_color;
uniform float spot_inner;
uniform float spot_outer;
uniform float k_c;
uniform float k_l;
uniform float k_q;

out vec4 outColor;

float band(float x) {
    if (x >= 0.75) {
        return 1.0;
    } else if (x >= 0.5) {
        return 2.0 / 3.0;
    } else if (x >= 0.25) {
        return 1.0 / 3.0;
    }
    return 0.0;
}

void main() {
    vec3 N = normalize(v_normal);
    vec3 color = k_d * light_color * band(dot(N, normalize(light_dir)));

    vec3 L = spot_pos - v_position;
    float d = length(L);
    L /= d;
    float inside = smoothstep(spot_outer, spot_inner, dot(normalize(v_position - spot_pos), normalize(spot_dir)));
    float k = k_c + k_l * d + k_q * d * d;
    color += (k_d * spot_color) * (max(0.0, dot(L, N)) * inside / k);
    outColor = vec4(color, 1.0);
}
