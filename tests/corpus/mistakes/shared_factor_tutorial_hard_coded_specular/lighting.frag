#version 330 core
// Basic lighting the way the popular tutorials build it, with the object colour renamed to k_d.
out vec4 FragColor;

in vec3 Normal;
in vec3 FragPos;

uniform vec3 light_dir;
uniform vec3 camera_pos;
uniform vec3 light_color;
uniform vec3 k_d;

void main()
{
    // ambient: a fraction of the light's colour
    float ambientStrength = 0.1;
    vec3 ambient = ambientStrength * light_color;

    // diffuse
    vec3 norm = normalize(Normal);
    vec3 lightDir = normalize(light_dir);
    float diff = max(dot(norm, lightDir), 0.0);
    vec3 diffuse = diff * light_color;

    // specular with a fixed strength and exponent
    float specularStrength = 0.5;
    vec3 viewDir = normalize(camera_pos - FragPos);
    vec3 reflectDir = reflect(-lightDir, norm);
    float spec = pow(max(dot(viewDir, reflectDir), 0.0), 32);
    vec3 specular = specularStrength * spec * light_color;

    vec3 result = (ambient + diffuse + specular) * k_d;
    FragColor = vec4(result, 1.0);
}
