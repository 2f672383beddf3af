#version 330

uniform mat4 matVP;
uniform mat4 matGeo;

layout (location = 0) in vec3 pos;
layout (location = 1) in vec3 normal;

out vec3 worldPos;
out vec3 worldNormal;

void main() {
	worldPos = (matGeo * vec4(pos, 1)).xyz;
	worldNormal = mat3(matGeo) * normal;
	gl_Position = matVP * matGeo * vec4(pos, 1);
}
