#version 330 core
// Exercise 6 starter vertex shader (published on the assignment page).
// It passes the world-space position, the world-space normal (not normalised) and the texture
// coordinates.  Task 3 (normal mapping) needs a vertex shader of your own that also builds the TBN.
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    // The scenes only rotate, uniformly scale and translate, so mat3(matGeo) transforms normals.
    v_normal = mat3(matGeo) * normal;
    v_uv = uv;
    gl_Position = matVP * world;
}
