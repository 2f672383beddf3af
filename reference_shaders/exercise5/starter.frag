#version 330 core
// Exercise 5 starter fragment shader (published on the assignment page).
// It declares every uniform the grader sets, under its canonical name, and writes black: replace the
// TODOs with the handout's terms (handout.md).  Inputs come from the starter vertex shader (world space).
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;    // camera position (world space)
uniform vec3 k_d;           // diffuse reflectivity k_D (all lights are diffuse only)

uniform vec3 light_dir;     // directional light: direction from the surface towards the light
uniform vec3 light_color;   // directional light colour C_L (toon-shaded)

uniform vec3 spot_pos;      // spot light position (world space)
uniform vec3 spot_dir;      // spot light axis: the direction the spot light shines in (unit length)
uniform vec3 spot_color;    // spot light colour C_S
uniform float spot_inner;   // cosine of the inner cone's half-angle (fully lit inside)
uniform float spot_outer;   // cosine of the outer cone's half-angle (dark outside); spot_outer < spot_inner

uniform float k_c;          // attenuation 1 / (k_c + k_l d + k_q d^2) of the spot light
uniform float k_l;
uniform float k_q;

uniform vec3 rim_color;     // bonus: rim light colour
uniform float rim_power;    // bonus: rim exponent

out vec4 outColor;

void main() {
    vec3 color = vec3(0.0);
    // TODO task 1: the spot light, diffuse only, with the smooth cone edge.
    // TODO task 2: attenuate the spot light with 1 / (k_c + k_l d + k_q d^2).
    // TODO task 3: the directional light, toon-shaded in four bands.
    // TODO bonus: the rim light.
    outColor = vec4(color, 1.0);
}
