#version 330 core
out vec4 FragColor;

in vec3 FragPos;
in vec3 Normal;

uniform vec3 viewPos;
uniform vec3 albedo;

uniform vec3 lightDirection;
uniform vec3 lightColor;

uniform vec3 spotPosition;
uniform vec3 spotDirection;
uniform vec3 spotColor;
uniform float cutOff;
uniform float outerCutOff;
uniform float attConstant;
uniform float attLinear;
uniform float attQuadratic;

uniform vec3 rimColor;
uniform float rimPower;

void main()
{
    vec3 norm = normalize(Normal);

    // toon-shaded directional light: four bands
    float diff = max(dot(norm, normalize(lightDirection)), 0.0);
    float level = min(floor(diff * 4.0), 3.0) / 3.0;
    vec3 result = albedo * lightColor * level;

    // spot light with a soft edge (the linear ramp)
    vec3 lightDir = normalize(spotPosition - FragPos);
    float theta = dot(lightDir, normalize(-spotDirection));
    float epsilon = cutOff - outerCutOff;
    float intensity = clamp((theta - outerCutOff) / epsilon, 0.0, 1.0);
    float distance = length(spotPosition - FragPos);
    float attenuation = 1.0 / (attConstant + attLinear * distance + attQuadratic * (distance * distance));
    float spotDiff = max(dot(norm, lightDir), 0.0);
    result += albedo * spotColor * spotDiff * intensity * attenuation;

    // rim
    vec3 viewDir = normalize(viewPos - FragPos);
    result += rimColor * pow(1.0 - max(dot(norm, viewDir), 0.0), rimPower);

    FragColor = vec4(result, 1.0);
}
