#version 330 core
out vec4 FragColor;

in vec3 v_normal;
in vec3 v_position;

uniform vec3 light_dir;
uniform vec3 camera_pos;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

void main()
{
    vec3 ambient = 0.1 * light_color;

    vec3 norm = normalize(v_normal);
    // wrap lighting: light reaches a little past the terminator
    const float wrap = 0.1;
    float diff = max((dot(norm, light_dir) + wrap) / (1.0 + wrap), 0.0);
    vec3 diffuse = diff * light_color;

    vec3 viewDir = normalize(camera_pos - v_position);
    vec3 reflectDir = reflect(-light_dir, norm);
    vec3 specular = k_s * pow(max(dot(viewDir, reflectDir), 0.0), shininess) * light_color;

    FragColor = vec4((ambient + diffuse + specular) * k_d, 1.0);
}
