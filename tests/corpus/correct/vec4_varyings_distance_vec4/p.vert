#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo;
out vec4 worldPos; out vec4 worldNormal;
void main() {
    worldPos = matGeo * vec4(pos, 1.0);
    worldNormal = matGeo * vec4(normal, 0.0);
    gl_Position = matVP * worldPos;
}