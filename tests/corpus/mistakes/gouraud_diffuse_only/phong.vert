#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 v_position;
out vec3 v_normal;
out vec3 v_diffuse;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_position = world.xyz;
    v_normal = mat3(matGeo) * normal;
    v_diffuse = k_d * max(dot(normalize(v_normal), light_dir), 0.0) * light_color;
    gl_Position = matVP * world;
}
