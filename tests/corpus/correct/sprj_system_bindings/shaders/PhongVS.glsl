#version 330

// SHADERed auto-bound "matMVP" to ViewProjection (no model matrix), so the model matrix is applied here
uniform mat4 matMVP;
uniform mat4 uWorld;

layout (location = 0) in vec3 pos;
layout (location = 1) in vec3 normal;

out vec3 wPos;
out vec3 wNormal;

void main() {
	vec4 world = uWorld * vec4(pos, 1);
	wPos = world.xyz;
	wNormal = mat3(uWorld) * normal;
	gl_Position = matMVP * world;
}
