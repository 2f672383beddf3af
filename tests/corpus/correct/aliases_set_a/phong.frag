#version 330 core
in vec3 fragPos;
in vec3 fragNormal;
uniform vec3 eyePos;
uniform vec3 ambientLight;
uniform vec3 Ka;
uniform vec3 Kd;
uniform vec3 Ks;
uniform vec3 lightDirection;
uniform vec3 lightIntensity;
uniform float specularExponent;
uniform vec3 pointLightPosition;
uniform vec3 pointLightIntensity;
out vec4 FragColor;
void main() {
    vec3 n = normalize(fragNormal);
    vec3 v = normalize(eyePos - fragPos);
    vec3 l = normalize(lightDirection);
    vec3 result = Ka * ambientLight;
    result += Kd * max(dot(n, l), 0.0) * lightIntensity;
    result += Ks * pow(max(dot(reflect(-l, n), v), 0.0), specularExponent) * lightIntensity;
    vec3 pl = pointLightPosition - fragPos;
    float dist = length(pl);
    pl /= dist;
    vec3 pi = pointLightIntensity / (dist * dist);
    result += Kd * max(dot(n, pl), 0.0) * pi + Ks * pow(max(dot(reflect(-pl, n), v), 0.0), specularExponent) * pi;
    FragColor = vec4(result, 1.0);
}
