#version 330 core
layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;

uniform mat4 viewProjection;
uniform mat4 matModel;

out vec3 position;
out vec3 normal;

void main() {
    vec4 world = matModel * vec4(inPosition, 1.0);
    position = world.xyz;
    normal = mat3(matModel) * inNormal;
    gl_Position = viewProjection * world;
}
