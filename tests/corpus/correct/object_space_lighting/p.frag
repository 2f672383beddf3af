#version 330 core
in vec3 oPos;
in vec3 oNormal;
uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
out vec4 fragColor;
vec3 lobe(vec3 N, vec3 L, vec3 V) { return vec3(pow(max(dot(reflect(-L, N), V), 0.0), shininess)); }

uniform mat4 matGeo;
void main() {
    mat4 inv = inverse(matGeo);
    vec3 N = normalize(oNormal);
    vec3 camObj = (inv * vec4(camera_pos, 1.0)).xyz;
    vec3 V = normalize(camObj - oPos);
    vec3 L = normalize(mat3(inv) * light_dir);
    fragColor = vec4(k_a * ambient_color + (k_d * max(dot(N, L), 0.0) + k_s * lobe(N, L, V)) * light_color, 1.0);
}