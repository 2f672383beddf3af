#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 worldPos;
out vec3 worldNormal;

void main() {
    worldPos = vec3(matGeo * vec4(pos, 1.0));
    // normalised here already, and again in the fragment shader
    worldNormal = normalize(mat3(matGeo) * normal);
    gl_Position = matVP * vec4(worldPos, 1.0);
}
