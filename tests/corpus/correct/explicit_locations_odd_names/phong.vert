#version 330 core
layout(location = 1) in vec3 n_in;
layout(location = 0) in vec3 p_in;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 v_position;
out vec3 v_normal;
void main() {
    vec4 world = matGeo * vec4(p_in, 1.0);
    v_position = world.xyz;
    v_normal = mat3(matGeo) * n_in;
    gl_Position = matVP * world;
}
