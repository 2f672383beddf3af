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
uniform vec3 point_light_pos;
uniform vec3 point_light_color;
out vec4 fragColor;
vec3 lobe(vec3 N, vec3 L, vec3 V) { return vec3(pow(max(dot(reflect(-L, N), V), 0.0), shininess)); }

uniform mat4 matGeo;
void main() {
    mat4 inv = inverse(matGeo);
    vec3 N = normalize(oNormal);
    vec3 V = normalize((inv * vec4(camera_pos, 1.0)).xyz - oPos);
    vec3 L = normalize(mat3(inv) * light_dir);
    vec3 c = k_a * ambient_color + (k_d * max(dot(N, L), 0.0) + k_s * lobe(N, L, V)) * light_color;
    vec3 lpObj = (inv * vec4(point_light_pos, 1.0)).xyz;
    vec3 toP = lpObj - oPos; float d = length(toP); vec3 Lp = toP / d;   // distance in object units
    c += (k_d * max(dot(N, Lp), 0.0) + k_s * lobe(N, Lp, V)) * point_light_color / (d * d);
    fragColor = vec4(c, 1.0);
}