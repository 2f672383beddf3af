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

void main()
{
    vec3 norm = normalize(Normal);
    vec3 viewDir = normalize(viewPos - FragPos);

    // ambient
    vec3 ambient = Ka * ambientColor;

    // directional light
    vec3 lightDirection = normalize(lightDir);
    float diff = max(dot(norm, lightDirection), 0.0);
    vec3 reflectDir = reflect(-lightDirection, norm);
    float spec = pow(max(dot(viewDir, reflectDir), 0.0), shininess);
    vec3 result = ambient + (Kd * diff + Ks * spec) * lightColor;

    // point light
    vec3 toLight = lightPos - FragPos;
    float distance = length(toLight);
    vec3 pointDir = toLight / distance;
    float attenuation = 1.0 / (distance * distance);
    float pdiff = max(dot(norm, pointDir), 0.0);
    float pspec = pow(max(dot(viewDir, reflect(-pointDir, norm)), 0.0), shininess);
    result += (Kd * pdiff + Ks * pspec) * pointLightColor * attenuation;

    FragColor = vec4(result, 1.0);
}
