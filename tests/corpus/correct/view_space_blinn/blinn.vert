#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matProj;
uniform mat4 matV;
uniform mat4 matGeo;

out vec3 eyePosition;   // the fragment, in eye space
out vec3 eyeNormal;

void main() {
    mat4 modelView = matV * matGeo;
    vec4 p = modelView * vec4(pos, 1.0);
    eyePosition = p.xyz;
    eyeNormal = mat3(modelView) * normal;
    gl_Position = matProj * p;
}
