#version 330 core
out vec4 FragColor;

in vec3 FragPos;
in vec3 Normal;

uniform vec3 viewPos;
uniform vec3 ambientColor;
uniform vec3 lightDir;
uniform vec3 lightColor;
uniform vec3 lightPos;
uniform vec3 pointLightColor;
uniform vec3 Ka;
uniform vec3 Kd;
uniform vec3 Ks;
uniform float shininess;

// Blinn-Phong (bonus): half vector instead of reflect
vec3 blinnPhong(vec3 norm, vec3 lightDirection, vec3 viewDir, vec3 color)
{
    float diff = max(dot(norm, lightDirection), 0.0);
    vec3 diffuse = diff * Kd * color;
    vec3 halfwayDir = normalize(lightDirection + viewDir);
    float spec = pow(max(dot(norm, halfwayDir), 0.0), shininess * 4.0);
    vec3 specular = Ks * spec * color;
    return diffuse + specular;
}

void main()
{
    vec3 norm = normalize(Normal);
    vec3 viewDir = normalize(viewPos - FragPos);

    vec3 ambient = Ka * ambientColor;

    vec3 result = ambient + blinnPhong(norm, normalize(lightDir), viewDir, lightColor);

    float distance = length(lightPos - FragPos);
    float attenuation = 1.0 / (distance * distance);
    result += blinnPhong(norm, normalize(lightPos - FragPos), viewDir, pointLightColor * attenuation);

    FragColor = vec4(result, 1.0);
}
