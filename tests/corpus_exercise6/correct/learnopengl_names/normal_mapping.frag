#version 330 core
out vec4 FragColor;

in vec3 FragPos;
in vec2 TexCoords;
in vec3 Tw;
in vec3 Bw;
in vec3 Nw;

uniform sampler2D diffuseMap;
uniform sampler2D specularMap;
uniform sampler2D normalMap;
uniform vec3 lightDir;
uniform vec3 lightColor;
uniform vec3 ambient;
uniform vec3 viewPos;
uniform vec3 Ks;
uniform float shine;

void main()
{
    vec3 color = pow(texture(diffuseMap, TexCoords).rgb, vec3(2.2));
    vec3 normal = texture(normalMap, TexCoords).rgb;
    normal = normalize(normal * 2.0 - 1.0);
    mat3 TBN = mat3(Tw, Bw, Nw);
    normal = normalize(TBN * normal);
    vec3 lightVec = normalize(lightDir);
    float diff = max(dot(lightVec, normal), 0.0);
    vec3 viewDir = normalize(viewPos - FragPos);
    vec3 halfwayDir = normalize(lightVec + viewDir);
    float spec = pow(max(dot(normal, halfwayDir), 0.0), shine);
    vec3 result = ambient * color + diff * color * lightColor
                + Ks * texture(specularMap, TexCoords).r * spec * lightColor;
    FragColor = vec4(result, 1.0);
}
