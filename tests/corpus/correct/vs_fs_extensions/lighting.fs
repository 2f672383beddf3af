#version 330 core
in vec3 position;
in vec3 normal;

uniform vec3 camPos;
uniform vec3 ambient_color;
uniform vec3 kd;
uniform vec3 ka;
uniform vec3 ks;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform float shininess;

out vec4 color;

void main() {
    vec3 n = normalize(normal);
    vec3 v = normalize(camPos - position);
    vec3 r = reflect(-light_dir, n);
    float diffuse = max(dot(n, light_dir), 0.0);
    float specular = pow(max(dot(r, v), 0.0), shininess);
    color = vec4(ka * ambient_color + (kd * diffuse + ks * specular) * light_color, 1.0);
}
