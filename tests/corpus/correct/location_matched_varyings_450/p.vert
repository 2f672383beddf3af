#version 450 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo;
layout(location = 0) out vec3 outWorldPos;
layout(location = 1) out vec3 outWorldNormal;
void main() {
    vec4 w = matGeo * vec4(pos, 1.0);
    outWorldPos = w.xyz;
    outWorldNormal = mat3(matGeo) * normal;
    gl_Position = matVP * w;
}