#version 330 core
in vec3 tint;
out vec4 outColor;
void main() { outColor = vec4(tint, 1.0); }
