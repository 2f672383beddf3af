#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_objPos;
uniform float uTime;
void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    v_normal = mat3(matGeo) * normal;
    v_uv = pos.xy * 0.5 + 0.5;
    v_objPos = pos;
    gl_Position = matVP * world;
}
