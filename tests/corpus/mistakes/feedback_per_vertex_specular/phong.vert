#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;
uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec3 v_color;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    vec3 N = normalize(mat3(matGeo) * normal);
    vec3 V = normalize(camera_pos - world.xyz);
    vec3 R = reflect(-light_dir, N);
    v_color = k_a * ambient_color
            + k_d * max(dot(N, light_dir), 0.0) * light_color
            + k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    gl_Position = matVP * world;
}
