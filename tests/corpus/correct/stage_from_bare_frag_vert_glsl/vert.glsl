#version 330 core
layout (location = 0) in vec3 inPos;
layout (location = 1) in vec3 normal;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 v_position;
out vec3 v_normal;
void main() {
    v_position = vec3(matGeo * vec4(inPos, 1.0));
    v_normal = mat3(matGeo) * normal;
    gl_Position = matVP * vec4(v_position, 1.0);
}
