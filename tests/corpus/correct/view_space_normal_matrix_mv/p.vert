#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo; uniform mat4 matView;
out vec3 vsPos; out vec3 vsNormal;
void main() {
    mat4 mv = matView * matGeo;
    vsPos = (mv * vec4(pos, 1.0)).xyz;
    vsNormal = mat3(transpose(inverse(mv))) * normal;
    gl_Position = matVP * matGeo * vec4(pos, 1.0);
}