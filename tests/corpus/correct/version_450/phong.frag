#version 450
layout(location = 0) in vec3 inWorldPos;
layout(location = 1) in vec3 inWorldNormal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

layout(location = 0) out vec4 fragColor;

void main() {
    const vec3 N = normalize(inWorldNormal);
    const vec3 V = normalize(camera_pos - inWorldPos);
    const vec3 R = reflect(-light_dir, N);
    vec3 c = k_a * ambient_color;
    c += k_d * max(dot(N, light_dir), 0.0) * light_color;
    c += k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    fragColor = vec4(c, 1.0);
}
