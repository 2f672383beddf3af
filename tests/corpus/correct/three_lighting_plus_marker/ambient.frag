#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 ambient_color;
uniform vec3 k_a;
out vec4 fragColor;
void main() { fragColor = vec4(k_a * ambient_color, 1.0); }