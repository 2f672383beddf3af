#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matProj; uniform mat4 matView; uniform mat4 matGeo;
smooth out vec3 v_position; smooth out vec3 v_normal;
invariant gl_Position;
void main() {
    v_position = (matGeo * vec4(pos, 1.0)).xyz;
    v_normal = normalize(mat3(matGeo) * normal);
    gl_Position = matProj * matView * matGeo * vec4(pos, 1.0);
}