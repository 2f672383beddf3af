#version 330

in vec3 wPos;
in vec3 wNormal;

uniform vec3 eye;
uniform vec3 ambientLight;
uniform vec3 Ka;
uniform vec3 lightDirection;
uniform vec3 lightColor;
uniform vec3 Kd;
uniform vec3 Ks;
uniform float shininess;

out vec4 outColor;

void main() {
	vec3 N = normalize(wNormal);
	vec3 L = normalize(lightDirection);
	vec3 V = normalize(eye - wPos);

	vec3 color = Ka * ambientLight;
	float NdotL = dot(N, L);
	if (NdotL > 0.0) {
		vec3 R = reflect(-L, N);
		color += Kd * NdotL * lightColor;
		color += Ks * pow(max(dot(R, V), 0.0), shininess) * lightColor;
	}
	outColor = vec4(color, 1);
}
