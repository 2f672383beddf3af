#version 330 core
// Exercise 4, tasks 1-3 and the point-light bonus: the Phong reflection model.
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
uniform vec3 point_light_pos;
uniform vec3 point_light_color;

out vec4 outColor;

vec3 shade(vec3 N, vec3 L, vec3 V, vec3 C) {
    float diffuse = max(dot(N, L), 0.0);
    vec3 R = reflect(-L, N);
    float specular = pow(max(dot(R, V), 0.0), shininess);
    return (k_d * diffuse + k_s * specular) * C;
}

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 color = k_a * ambient_color + shade(N, light_dir, V, light_color);
    vec3 to_light = point_light_pos - v_position;
    float d = distance(point_light_pos, v_position);
    color += shade(N, normalize(to_light), V, point_light_color / (d * d));
    outColor = vec4(color, 1.0);
}
