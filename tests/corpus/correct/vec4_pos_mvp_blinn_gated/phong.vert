#version 330 core
layout(location = 0) in vec4 position;
layout(location = 1) in vec3 normal;
uniform mat4 modelViewProjection;
uniform mat4 model;
out vec3 worldPos;
out vec3 worldN;
void main() {
    worldPos = (model * position).xyz;
    worldN = mat3(model) * normal;
    gl_Position = modelViewProjection * position;
}
