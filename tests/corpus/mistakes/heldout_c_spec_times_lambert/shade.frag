#version 330 core
in vec3 vWorldPos;
in vec3 vNormal;
out vec4 outColor;

uniform vec3 uCameraPos;
uniform vec3 uAmbientColor;
uniform vec3 uKa;
uniform vec3 uKd;
uniform vec3 uKs;
uniform float uShininess;
uniform vec3 uLightDir;
uniform vec3 uLightColor;
uniform vec3 uPointLightPos;
uniform vec3 uPointLightColor;

float lambert(vec3 n, vec3 l) {
    return max(dot(n, l), 0.0);
}

float phong(vec3 n, vec3 l, vec3 v) {
    vec3 r = reflect(-l, n);
    float rv = max(dot(r, v), 0.0);
    return pow(rv, uShininess);
}

vec3 shade(vec3 n, vec3 l, vec3 v, vec3 radiance) {
    return (uKd * lambert(n, l) + uKs * phong(n, l, v) * lambert(n, l)) * radiance;
}

float falloff(float d) {
    return 1.0 / (d * d);
}

void main() {
    vec3 n = normalize(vNormal);
    vec3 v = normalize(uCameraPos - vWorldPos);
    vec3 c = uKa * uAmbientColor;
    c += shade(n, normalize(uLightDir), v, uLightColor);
    vec3 toP = uPointLightPos - vWorldPos;
    float d = length(toP);
    c += shade(n, toP / d, v, uPointLightColor * falloff(d));
    outColor = vec4(c, 1.0);
}
