#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 uModelMat;
uniform mat4 uViewMat;
uniform mat4 uProjectionMat;

out vec3 vWorldPos;
out vec3 vWorldNormal;

void main() {
    vec4 world = uModelMat * vec4(pos, 1.0);
    vWorldPos = world.xyz;
    vWorldNormal = mat3(uModelMat) * normal;
    gl_Position = uProjectionMat * uViewMat * world;
}
