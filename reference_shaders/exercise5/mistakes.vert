#version 330 core
// The starter vertex shader with the switches of the mistake catalogue (assignment.toml, [[mistakes]]):
//   MISTAKE_VERTEX_NORMALISE  the normal is normalised here only (used with MISTAKE_NO_RENORMALISATION)
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
#ifdef MISTAKE_VERTEX_NORMALISE
    v_normal = normalize(mat3(matGeo) * normal);
#else
    v_normal = mat3(matGeo) * normal;
#endif
    gl_Position = matVP * world;
}
