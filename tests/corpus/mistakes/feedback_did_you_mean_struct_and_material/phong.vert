#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 mvpMatrix;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    v_normal = mat3(matGeo) * normal;
    gl_Position = mvpMatrix * vec4(pos, 1.0);
}
