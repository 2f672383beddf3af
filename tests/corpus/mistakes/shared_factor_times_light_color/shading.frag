#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 color;

const float AMBIENT = 0.2;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 surface = AMBIENT * k_d                       // ambient from the surface colour
                 + k_d * max(dot(N, light_dir), 0.0)
                 + k_s * pow(max(dot(R, V), 0.0), shininess);
    color = vec4(surface * light_color, 1.0);         // everything lit by the light's colour
}
