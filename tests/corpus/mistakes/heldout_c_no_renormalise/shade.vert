#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 vWorldPos;
out vec3 vNormal;
void main() {
    vec4 w = matGeo * vec4(pos, 1.0);
    vWorldPos = w.xyz;
    vNormal = mat3(matGeo) * normal;
    gl_Position = matVP * w;
}
