#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform float shininess;

out vec4 FragColor;

void main() {
    vec3 normal = normalize(v_normal);
    vec3 lightDir = normalize(light_dir);
    vec3 viewDir = normalize(camera_pos - v_position);
    vec3 halfwayDir = normalize(lightDir + viewDir);

    vec3 ambient = 0.05 * light_color;
    vec3 diffuse = max(dot(normal, lightDir), 0.0) * light_color;
    vec3 specular = 0.3 * pow(max(dot(normal, halfwayDir), 0.0), shininess) * light_color;

    FragColor = vec4((ambient + diffuse + specular) * k_d, 1.0);
}
