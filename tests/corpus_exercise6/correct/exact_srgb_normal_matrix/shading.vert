#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
layout(location = 3) in vec4 tangent;

uniform mat4 matMVP;
uniform mat4 matGeo;
uniform mat3 normalMatrix;

out vec3 v_world;
out vec2 v_uv;
out vec3 v_t;
out vec3 v_b;
out vec3 v_n;

void main() {
    v_world = (matGeo * vec4(pos, 1.0)).xyz;
    vec3 n = normalize(normalMatrix * normal);
    vec3 t = normalize(mat3(matGeo) * tangent.xyz);
    t = normalize(t - n * dot(n, t));
    v_t = t;
    v_n = n;
    v_b = tangent.w * cross(n, t);
    v_uv = uv;
    gl_Position = matMVP * vec4(pos, 1.0);
}
