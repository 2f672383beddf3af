#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;
uniform mat4 matView;

// everything is passed in view (eye) space, so the camera sits at the origin
out vec3 posView;
out vec3 normalView;

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    posView = (matView * world).xyz;
    normalView = mat3(matView) * mat3(matGeo) * normal;
    gl_Position = matVP * world;
}
