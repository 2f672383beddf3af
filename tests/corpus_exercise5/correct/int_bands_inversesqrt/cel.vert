#version 330 core
layout(location = 0) in vec3 vertexPosition;
layout(location = 1) in vec3 vertexNormal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 v_position;
out vec3 v_normal;

void main() {
    vec4 w = matGeo * vec4(vertexPosition, 1.0);
    v_position = w.xyz;
    v_normal = mat3(matGeo) * vertexNormal;
    gl_Position = matVP * w;
}
