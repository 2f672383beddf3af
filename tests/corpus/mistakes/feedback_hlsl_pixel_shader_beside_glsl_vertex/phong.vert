#version 330 core
// Exercise 4 starter vertex shader (published on the assignment page).
// It passes the world-space position and the world-space normal (not normalised) to the fragment shader.
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    // Objects are only rotated, uniformly scaled and translated, so mat3(matGeo) transforms normals.
    v_normal = mat3(matGeo) * normal;
    gl_Position = matVP * world;
}
