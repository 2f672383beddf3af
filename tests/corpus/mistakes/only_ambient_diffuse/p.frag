#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
out vec4 fragColor;

void main() {
    vec3 N = normalize(v_normal);
    float diff = max(dot(N, normalize(light_dir)), 0.0);
    fragColor = vec4(k_a * ambient_color + k_d * diff * light_color, 1.0);
}