#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 CameraPosition3;
uniform vec3 ambient_intensity;
uniform vec3 k_ambient;
uniform vec3 lightDir;
uniform vec3 light_intensity;
uniform vec3 k_diffuse;
uniform vec3 k_specular;
uniform float alpha;
uniform vec3 lightPosition;
uniform vec3 pointLightColor;
out vec4 color;
void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(CameraPosition3 - v_position);
    vec3 amb = k_ambient * ambient_intensity;
    vec3 dif = k_diffuse * max(dot(n, lightDir), 0.0) * light_intensity;
    vec3 spe = k_specular * pow(max(dot(reflect(-lightDir, n), v), 0.0), alpha) * light_intensity;
    vec3 pl = normalize(lightPosition - v_position);
    float dd = pow(distance(lightPosition, v_position), 2.0);
    vec3 pc = pointLightColor / dd;
    vec3 pt = (k_diffuse * max(dot(n, pl), 0.0) + k_specular * pow(max(dot(reflect(-pl, n), v), 0.0), alpha)) * pc;
    color = vec4(amb + dif + spe + pt, 1.0);
}
