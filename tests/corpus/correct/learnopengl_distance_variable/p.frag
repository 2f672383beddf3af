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
uniform vec3 point_light_pos;
uniform vec3 point_light_color;
out vec4 fragColor;

void main() {
    vec3 norm = normalize(v_normal);
    vec3 viewDir = normalize(camera_pos - v_position);
    vec3 lightDir = normalize(light_dir);
    vec3 reflectDir = reflect(-lightDir, norm);
    vec3 result = k_a * ambient_color;
    result += k_d * max(dot(norm, lightDir), 0.0) * light_color;
    result += k_s * pow(max(dot(viewDir, reflectDir), 0.0), shininess) * light_color;
    float distance = length(point_light_pos - v_position);
    float attenuation = 1.0 / (distance * distance);
    vec3 pDir = normalize(point_light_pos - v_position);
    vec3 pRef = reflect(-pDir, norm);
    result += attenuation * point_light_color * (k_d * max(dot(norm, pDir), 0.0) + k_s * pow(max(dot(viewDir, pRef), 0.0), shininess));
    fragColor = vec4(result, 1.0);
}