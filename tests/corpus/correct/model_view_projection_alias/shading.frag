#version 330 core
in vec3 surfacePos;
in vec3 surfaceNormal;

uniform vec3 eyePos;
uniform vec3 ambient_light;
uniform vec3 k_ambient;
uniform vec3 light_direction;
uniform vec3 light_intensity;
uniform vec3 k_diffuse;
uniform vec3 k_specular;
uniform float specular_exponent;

out vec4 result;

void main() {
    vec3 N = normalize(surfaceNormal);
    vec3 L = normalize(light_direction);
    vec3 V = normalize(eyePos - surfacePos);
    vec3 R = reflect(-L, N);

    vec3 I = k_ambient * ambient_light;
    I += k_diffuse * max(dot(N, L), 0.0) * light_intensity;
    I += k_specular * pow(max(dot(R, V), 0.0), specular_exponent) * light_intensity;
    result = vec4(I, 1.0);
}
