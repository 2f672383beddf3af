#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 P;
out vec3 Nrm;

void main() {
    P = (matGeo * vec4(pos, 1.0)).xyz;
    Nrm = mat3(matGeo) * normal;
    gl_Position = matVP * vec4(P, 1.0);
}
