#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matGeo;
uniform mat4 matView;
uniform mat4 matProj;

out vec3 p_eye;
out vec3 n_eye;

void main() {
    vec4 eye = matView * matGeo * vec4(pos, 1.0);
    p_eye = eye.xyz;
    n_eye = mat3(matView) * mat3(matGeo) * normal;
    gl_Position = matProj * eye;
}
