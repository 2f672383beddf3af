#version 330 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;

uniform mat4 matMVP;
uniform mat4 matGeo;

out vec4 vWorld;
out vec3 vN;

void main() {
    vWorld = matGeo * vec4(aPosition, 1.0);
    vN = (matGeo * vec4(aNormal, 0.0)).xyz;
    gl_Position = matMVP * vec4(aPosition, 1.0);
}
