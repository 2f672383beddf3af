#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
uniform mat4 matVP; uniform mat4 matGeo;
out VS_OUT { centroid vec3 FragPos; centroid vec3 Normal; } vs_out;
void main() {
    vs_out.FragPos = vec3(matGeo * vec4(pos, 1.0));
    vs_out.Normal = mat3(matGeo) * normal;
    gl_Position = matVP * vec4(vs_out.FragPos, 1.0);
}