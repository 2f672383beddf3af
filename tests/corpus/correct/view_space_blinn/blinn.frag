#version 330 core
in vec3 eyePosition;
in vec3 eyeNormal;

uniform mat4 matV;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 frag_color;

void main() {
    vec3 N = normalize(eyeNormal);
    vec3 L = normalize((matV * vec4(light_dir, 0.0)).xyz);   // w = 0: a direction
    vec3 V = normalize(-eyePosition);
    vec3 H = normalize(L + V);
    vec3 color = k_a * ambient_color
               + (k_d * max(dot(N, L), 0.0) + k_s * pow(max(dot(N, H), 0.0), shininess)) * light_color;
    frag_color = vec4(color, 1.0);
}
