#version 330

uniform mat4 matVP;
uniform mat4 matGeo;

layout (location = 0) in vec3 pos;
layout (location = 1) in vec3 normal;

out vec3 fragPos;
out vec3 fragNormal;

void main() {
	vec4 world = matGeo * vec4(pos, 1);
	fragPos = world.xyz;
	fragNormal = mat3(matGeo) * normal;
	gl_Position = matVP * world;
}
