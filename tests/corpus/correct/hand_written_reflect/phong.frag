#version 330 core
in vec3 fragPos;
in vec3 fragNormal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 color;

void main() {
    vec3 n = normalize(fragNormal);
    vec3 l = light_dir;
    vec3 v = normalize(camera_pos - fragPos);

    float ndotl = dot(n, l);
    // reflection of the incoming light about the normal, written out by hand
    vec3 r = 2.0 * ndotl * n - l;

    vec3 I = k_a * ambient_color
           + (k_d * max(ndotl, 0.0) + k_s * pow(max(dot(r, v), 0.0), shininess)) * light_color;
    color = vec4(I, 1.0);
}
