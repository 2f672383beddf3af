#version 330

// Draws the light's position as a small flat-coloured sphere.
uniform vec3 color;

out vec4 outColor;

void main() {
	outColor = vec4(color, 1.0);
}
