#version 330 core
// Exercise 5: spot light, attenuation, toon shading and a rim light.
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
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

out vec4 outColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);

    // task 3: the directional light, toon-shaded
    float ndl = max(dot(N, normalize(light_dir)), 0.0);
    float band = min(floor(ndl * 4.0), 3.0) / 3.0;
    vec3 color = k_d * band * light_color;

    // tasks 1 and 2: the spot light
    vec3 Ls = normalize(spot_pos - v_position);
    float cosTheta = dot(-Ls, spot_dir);
    float cone = smoothstep(spot_inner, spot_outer, cosTheta);
    float d = distance(spot_pos, v_position);
    float att = 1.0 / (k_c + k_l * d + k_q * d * d);
    color += k_d * max(dot(N, Ls), 0.0) * cone * att * spot_color;

    // bonus: the rim light
    float rim = pow(1.0 - max(dot(N, V), 0.0), rim_power);
    color += rim * rim_color;

    outColor = vec4(color, 1.0);
}
