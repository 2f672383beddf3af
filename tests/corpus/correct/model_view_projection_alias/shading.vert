#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 vertexNormal;

uniform mat4 modelViewProjection;
uniform mat4 modelMatrix;

out vec3 surfacePos;
out vec3 surfaceNormal;

void main() {
    surfacePos = (modelMatrix * vec4(position, 1.0)).xyz;
    surfaceNormal = mat3(modelMatrix) * vertexNormal;
    gl_Position = modelViewProjection * vec4(position, 1.0);
}
