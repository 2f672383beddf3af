#version 330 core
// Blinn-Phong, directional light only.
in vec3 v_position;
in vec3 v_normal;
out vec4 color;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_a;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

void main()
{
    vec3 n = normalize(v_normal);
    vec3 l = normalize(light_dir);
    vec3 v = normalize(camera_pos - v_position);
    vec3 h = normalize(l + v);
    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * light_color * max(dot(n, l), 0.0);
    vec3 specular = k_s * light_color * pow(max(dot(n, h), 0.0), shininess);
    color = vec4(ambient + diffuse + specular, 1.0);
}
