#version 330 core
in vec3 position;
in vec3 norm;
uniform mat4 matVP; uniform mat4 matGeo;
out vec3 v_position; out vec3 v_normal;
void main() {
    vec4 world = matGeo * vec4(position, 1.0);
    v_position = world.xyz;
    v_normal = mat3(matGeo) * norm;
    gl_Position = matVP * world;
}