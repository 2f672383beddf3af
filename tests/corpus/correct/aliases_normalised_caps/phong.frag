#version 330 core
in vec3 vPos;
in vec3 vNormal;
uniform vec3 u_cameraPos;
uniform vec3 uAmbientColor;
uniform vec3 uKa;
uniform vec3 uKd;
uniform vec3 uKs;
uniform vec3 uLightDir;
uniform vec3 uLightColor;
uniform float uShininess;
uniform vec3 uPointLightPos;
uniform vec3 uPointLightColor;
out vec4 outColor;
void main() {
    vec3 N = normalize(vNormal);
    vec3 V = normalize(u_cameraPos - vPos);
    vec3 c = uKa * uAmbientColor;
    c += uKd * max(dot(N, uLightDir), 0.0) * uLightColor;
    c += uKs * pow(max(dot(reflect(-uLightDir, N), V), 0.0), uShininess) * uLightColor;
    vec3 L = uPointLightPos - vPos;
    float d2 = dot(L, L);
    L = normalize(L);
    c += (uKd * max(dot(N, L), 0.0) + uKs * pow(max(dot(reflect(-L, N), V), 0.0), uShininess)) * uPointLightColor / d2;
    outColor = vec4(c, 1.0);
}
