#version 330 core
in VS_OUT {
    vec3 FragPos;
    vec3 Normal;
} fs_in;
uniform vec3 viewPos;
uniform vec3 ambientColor;
uniform vec3 ka;
uniform vec3 lightDir;
uniform vec3 lightColor;
uniform vec3 kd;
uniform vec3 ks;
uniform float shininess;
uniform vec3 lightPos;
uniform vec3 pointLightColor;
out vec4 FragColor;
void main() {
    vec3 norm = normalize(fs_in.Normal);
    vec3 viewDir = normalize(viewPos - fs_in.FragPos);
    vec3 ambient = ka * ambientColor;
    float diff = max(dot(norm, lightDir), 0.0);
    vec3 reflectDir = reflect(-lightDir, norm);
    float spec = pow(max(dot(viewDir, reflectDir), 0.0), shininess);
    vec3 result = ambient + (kd * diff + ks * spec) * lightColor;
    vec3 pDir = normalize(lightPos - fs_in.FragPos);
    float distance = length(lightPos - fs_in.FragPos);
    float attenuation = 1.0 / (distance * distance);
    float pdiff = max(dot(norm, pDir), 0.0);
    float pspec = pow(max(dot(viewDir, reflect(-pDir, norm)), 0.0), shininess);
    result += (kd * pdiff + ks * pspec) * pointLightColor * attenuation;
    FragColor = vec4(result, 1.0);
}
