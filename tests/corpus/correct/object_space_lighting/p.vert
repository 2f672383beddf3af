#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo;
out vec3 oPos; out vec3 oNormal;
void main() { oPos = pos; oNormal = normal; gl_Position = matVP * matGeo * vec4(pos, 1.0); }
