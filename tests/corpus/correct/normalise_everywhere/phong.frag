#version 330 core
in vec3 worldPos;
in vec3 worldNormal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 fragColor;

void main() {
    vec3 N = normalize(worldNormal);
    vec3 L = normalize(light_dir);
    vec3 V = normalize(camera_pos - worldPos);
    vec3 R = normalize(reflect(-L, N));

    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * max(dot(N, L), 0.0) * light_color;
    vec3 specular = k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;

    fragColor = vec4(ambient + diffuse + specular, 1.0);
}
