#version 330 core
layout(location = 0) in vec3 pos;
uniform mat4 matVP; uniform mat4 matGeo;
void main() { gl_Position = matVP * matGeo * vec4(pos, 1.0); }
