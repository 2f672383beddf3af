#version 330 core
// Exercise 6 reference vertex shader: the TBN in world space, built per vertex.
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec4 tangent;   // xyz: the direction of increasing u; w: handedness (±1)

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out mat3 v_tbn;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    mat3 model = mat3(matGeo);
    vec3 N = normalize(model * normal);
#ifdef MISTAKE_TANGENT_OBJECT_SPACE
    vec3 T = normalize(tangent.xyz);
#else
    vec3 T = normalize(model * tangent.xyz);
#endif
    T = normalize(T - dot(T, N) * N);   // Gram-Schmidt: T orthogonal to N
#ifdef MISTAKE_HANDEDNESS_IGNORED
    vec3 B = cross(N, T);
#elif defined(MISTAKE_BITANGENT_REVERSED)
    vec3 B = cross(T, N) * tangent.w;
#else
    vec3 B = cross(N, T) * tangent.w;
#endif
    v_normal = N;
    v_tbn = mat3(T, B, N);
    v_uv = uv;
    gl_Position = matVP * world;
}
