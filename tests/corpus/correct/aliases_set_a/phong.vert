#version 330 core
in vec3 in_position;
in vec3 in_normal;
uniform mat4 modelMatrix;
uniform mat4 matViewProjection;
out vec3 fragPos;
out vec3 fragNormal;
void main() {
    fragPos = vec3(modelMatrix * vec4(in_position, 1.0));
    fragNormal = mat3(modelMatrix) * in_normal;
    gl_Position = matViewProjection * vec4(fragPos, 1.0);
}
