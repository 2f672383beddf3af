#version 330 core
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 world_pos;
out vec3 world_normal;

void main() {
    world_pos = (matGeo * vec4(in_position, 1.0)).xyz;
    world_normal = mat3(matGeo) * in_normal;
    gl_Position = matVP * vec4(world_pos, 1.0);
}
