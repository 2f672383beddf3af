#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 objPos;
out vec3 objNormal;
void main() {
    objPos = pos;
    objNormal = normal;
    gl_Position = matVP * matGeo * vec4(pos, 1.0);
}
