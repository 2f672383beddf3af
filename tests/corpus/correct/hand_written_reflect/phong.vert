#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 fragPos;
out vec3 fragNormal;

void main() {
    vec4 p = matGeo * vec4(pos, 1.0);
    fragPos = p.xyz;
    fragNormal = mat3(matGeo) * normal;
    gl_Position = matVP * p;
}
