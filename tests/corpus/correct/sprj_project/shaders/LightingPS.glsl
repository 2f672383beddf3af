#version 330

in vec3 fragPos;
in vec3 fragNormal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
uniform vec3 point_light_pos;
uniform vec3 point_light_color;

out vec4 outColor;

vec3 lightContribution(vec3 N, vec3 L, vec3 V, vec3 C) {
	float diff = max(dot(N, L), 0.0);
	vec3 R = reflect(-L, N);
	float spec = pow(max(dot(R, V), 0.0), shininess);
	return (k_d * diff + k_s * spec) * C;
}

void main() {
	vec3 N = normalize(fragNormal);
	vec3 V = normalize(camera_pos - fragPos);

	vec3 color = k_a * ambient_color;
	color += lightContribution(N, light_dir, V, light_color);

	float d = distance(point_light_pos, fragPos);
	vec3 Lp = normalize(point_light_pos - fragPos);
	color += lightContribution(N, Lp, V, point_light_color / (d * d));

	outColor = vec4(color, 1.0);
}
