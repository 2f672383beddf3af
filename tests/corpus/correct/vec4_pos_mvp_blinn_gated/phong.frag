#version 330 core
in vec3 worldPos;
in vec3 worldN;
uniform vec3 camPos;
uniform vec3 ambient_light;
uniform vec3 ka;
uniform vec3 lightDir;
uniform vec3 lightColor;
uniform vec3 kd;
uniform vec3 ks;
uniform float shine;
out vec4 outColor;
void main() {
    vec3 N = normalize(worldN);
    vec3 V = normalize(camPos - worldPos);
    vec3 H = normalize(lightDir + V);
    float NdotL = dot(N, lightDir);
    vec3 c = ka * ambient_light;
    if (NdotL > 0.0) {
        c += kd * NdotL * lightColor;
        c += ks * pow(max(dot(N, H), 0.0), shine) * lightColor;
    }
    outColor = vec4(c, 1.0);
}
