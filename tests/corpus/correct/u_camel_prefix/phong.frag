#version 330 core
in vec3 vWorldPos;
in vec3 vWorldNormal;

uniform vec3 uCameraPos;
uniform vec3 uAmbientColor;
uniform vec3 uKa;
uniform vec3 uLightDir;
uniform vec3 uLightColor;
uniform vec3 uKd;
uniform vec3 uKs;
uniform float uShininess;

out vec4 oColor;

void main() {
    vec3 N = normalize(vWorldNormal);
    vec3 L = normalize(uLightDir);
    vec3 V = normalize(uCameraPos - vWorldPos);
    vec3 R = reflect(-L, N);

    vec3 ambient = uKa * uAmbientColor;
    vec3 diffuse = uKd * max(dot(N, L), 0.0) * uLightColor;
    vec3 specular = uKs * pow(max(dot(R, V), 0.0), uShininess) * uLightColor;
    oColor = vec4(ambient + diffuse + specular, 1.0);
}
