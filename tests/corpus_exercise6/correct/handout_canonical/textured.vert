#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec4 tangent;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 v_position;
out vec2 v_uv;
out mat3 v_tbn;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    vec3 N = normalize(mat3(matGeo) * normal);
    vec3 T = normalize(mat3(matGeo) * tangent.xyz);
    T = normalize(T - dot(T, N) * N);
    vec3 B = cross(N, T) * tangent.w;
    v_tbn = mat3(T, B, N);
    v_uv = uv;
    gl_Position = matVP * world;
}
