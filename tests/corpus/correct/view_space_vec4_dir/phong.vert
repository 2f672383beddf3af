#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matView;
uniform mat4 matProj;
uniform mat4 matGeo;
out vec3 eyePos;
out vec3 eyeNormal;
void main() {
    mat4 mv = matView * matGeo;
    vec4 p = mv * vec4(pos, 1.0);
    eyePos = p.xyz;
    eyeNormal = transpose(inverse(mat3(mv))) * normal;
    gl_Position = matProj * p;
}
