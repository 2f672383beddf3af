#version 330

in vec3 worldPos;
in vec3 worldNormal;

uniform vec3 cameraPos;
uniform vec3 ambientColor;
uniform vec3 ka;
uniform vec3 lightDir;
uniform vec3 lightColor;
uniform vec3 kd;
uniform vec3 ks;
uniform float shininess;
uniform vec3 pointLightPos;
uniform vec3 pointLightColor;

out vec4 outColor;

void main() {
	vec3 n = normalize(worldNormal);
	vec3 v = normalize(cameraPos - worldPos);

	vec3 ambient = ka * ambientColor;

	vec3 diffuse = kd * max(dot(n, lightDir), 0) * lightColor;
	vec3 r = reflect(-lightDir, n);
	vec3 specular = ks * pow(max(dot(r, v), 0), shininess) * lightColor;

	vec3 d = pointLightPos - worldPos;
	float falloff = 1.0 / dot(d, d);
	vec3 lp = normalize(d);
	vec3 rp = reflect(-lp, n);
	vec3 point = (kd * max(dot(n, lp), 0) + ks * pow(max(dot(rp, v), 0), shininess)) * pointLightColor * falloff;

	outColor = vec4(ambient + diffuse + specular + point, 1);
}
