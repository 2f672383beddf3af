#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo; uniform mat4 matView;
out vec3 vPos; out vec3 vNormal;
void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    vPos = (matView * world).xyz;
    vNormal = mat3(matView * matGeo) * normal;
    gl_Position = matVP * world;
}