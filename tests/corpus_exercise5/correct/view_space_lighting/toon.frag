#version 330 core
// Everything in view space: the camera is the origin, so no camera position is needed.
in vec3 p_eye;
in vec3 n_eye;

uniform mat4 matView;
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
uniform vec3 rim_color;
uniform float rim_power;

out vec4 color;

void main() {
    vec3 N = normalize(n_eye);
    vec3 V = normalize(-p_eye);
    vec3 L = normalize(mat3(matView) * light_dir);

    float level = min(floor(4.0 * max(dot(N, L), 0.0)), 3.0) / 3.0;
    vec3 rgb = level * k_d * light_color;

    vec3 S = (matView * vec4(spot_pos, 1.0)).xyz;
    vec3 axis = normalize(mat3(matView) * spot_dir);
    vec3 toS = S - p_eye;
    float d = length(toS);
    vec3 Ls = toS / d;
    float inCone = smoothstep(spot_outer, spot_inner, dot(-Ls, axis));
    rgb += k_d * spot_color * max(dot(N, Ls), 0.0) * inCone / (k_c + k_l * d + k_q * d * d);

    rgb += rim_color * pow(1.0 - max(dot(N, V), 0.0), rim_power);
    color = vec4(rgb, 1.0);
}
