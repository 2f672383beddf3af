#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform mat4 matView;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 frag_color;

void main() {
    // no camera uniform: the camera's world position is the translation column of the inverse view matrix
    vec3 eye = inverse(matView)[3].xyz;
    vec3 N = normalize(v_normal);
    vec3 V = normalize(eye - v_position);
    vec3 R = reflect(-light_dir, N);

    vec3 color = k_a * ambient_color;
    color += k_d * max(dot(N, light_dir), 0.0) * light_color;
    color += k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    frag_color = vec4(color, 1.0);
}
