#version 330 core
// Exercise 4 starter fragment shader (published on the assignment page).
// It declares every uniform the grader sets, under its canonical name, and writes black: replace the
// TODOs with the handout's terms.  Inputs come from the starter vertex shader (world space).
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;         // camera position (world space)

uniform vec3 ambient_color;      // ambient light A
uniform vec3 k_a;                // ambient reflectivity k_A

uniform vec3 light_dir;          // directional light: direction from the surface towards the light
uniform vec3 light_color;        // directional light colour C_L
uniform vec3 k_d;                // diffuse reflectivity k_D
uniform vec3 k_s;                // specular reflectivity k_S
uniform float shininess;         // shininess alpha

uniform vec3 point_light_pos;    // bonus: point light position (world space)
uniform vec3 point_light_color;  // bonus: point light colour, falling off with 1/d^2

out vec4 outColor;

void main() {
    vec3 color = vec3(0.0);
    // TODO task 1: the ambient term.
    // TODO task 2: the diffuse term (normalise the interpolated normal first).
    // TODO task 3: the Phong specular term, R = reflect(-L, N), V towards the camera.
    // TODO bonus: Blinn-Phong (a separate fragment shader) and the point light with 1/d^2 falloff.
    outColor = vec4(color, 1.0);
}
