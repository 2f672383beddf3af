#version 330 core
in vec3 P;
in vec3 Nw;
uniform vec3 cameraPosition;
uniform vec3 A;
uniform vec3 ambient_reflectivity;
uniform vec3 diffuse_reflectivity;
uniform vec3 specular_reflectivity;
uniform vec3 light_direction;
uniform vec3 C_L;
uniform float glossiness;
uniform vec3 light_pos;
uniform vec3 point_light_intensity;
out vec4 o;
vec3 lobe(vec3 N, vec3 L, vec3 V, vec3 C) {
    return (diffuse_reflectivity * max(dot(N, L), 0.0)
          + specular_reflectivity * pow(max(dot(reflect(-L, N), V), 0.0), glossiness)) * C;
}
void main() {
    vec3 N = normalize(Nw);
    vec3 V = normalize(cameraPosition - P);
    vec3 I = ambient_reflectivity * A + lobe(N, light_direction, V, C_L);
    float d = distance(light_pos, P);
    I += lobe(N, normalize(light_pos - P), V, point_light_intensity / (d * d));
    o = vec4(I, 1.0);
}
