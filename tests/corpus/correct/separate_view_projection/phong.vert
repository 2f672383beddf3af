#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matProj;
uniform mat4 matView;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;

void main() {
    v_position = (matGeo * vec4(pos, 1.0)).xyz;
    v_normal = mat3(matGeo) * normal;
    gl_Position = matProj * matView * matGeo * vec4(pos, 1.0);
}
