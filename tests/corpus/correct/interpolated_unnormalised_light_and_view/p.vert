#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo;
uniform vec3 camera_pos; uniform vec3 point_light_pos;
out vec3 v_normal; out vec3 v_toCamera; out vec3 v_toPoint;
void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    v_normal = mat3(matGeo) * normal;
    v_toCamera = camera_pos - world.xyz;      // affine in position: exact after interpolation
    v_toPoint = point_light_pos - world.xyz;
    gl_Position = matVP * world;
}