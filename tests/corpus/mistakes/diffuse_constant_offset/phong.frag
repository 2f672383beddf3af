#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 ambient = k_a * ambient_color;
    // "so the dark side is never completely black"
    float lambert = max(dot(N, light_dir), 0.0) + 0.08;
    vec3 diffuse = k_d * lambert * light_color;
    vec3 specular = k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    frag_color = vec4(ambient + diffuse + specular, 1.0);
}
