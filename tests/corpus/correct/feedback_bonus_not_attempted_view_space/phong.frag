#version 330 core
in vec3 posView;
in vec3 normalView;

uniform mat4 matView;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
uniform vec3 point_light_pos;
uniform vec3 point_light_color;

out vec4 outColor;

vec3 shade(vec3 N, vec3 L, vec3 V, vec3 C) {
    vec3 R = reflect(-L, N);
    float diff = max(dot(N, L), 0.0);
    float spec = pow(max(dot(R, V), 0.0), shininess);
    return (k_d * diff + k_s * spec) * C;
}

void main() {
    vec3 N = normalize(normalView);
    vec3 V = normalize(-posView);                       // camera at the origin of view space
    vec3 L = normalize(mat3(matView) * light_dir);      // a direction: rotate only

    vec3 color = k_a * ambient_color;
    color += shade(N, L, V, light_color);

    vec3 lightPosView = (matView * vec4(point_light_pos, 1.0)).xyz;
    vec3 toLight = lightPosView - posView;
    float dist2 = dot(toLight, toLight);
    color += shade(N, normalize(toLight), V, point_light_color / dist2);

    outColor = vec4(color, 1.0);
}
