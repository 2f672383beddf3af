#version 330 core
in vec3 P;
in vec3 Nrm;

uniform vec3 camera_pos;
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

vec3 blinnPhong(vec3 N, vec3 L, vec3 V, vec3 radiance) {
    float NdotL = dot(N, L);
    if (NdotL <= 0.0) {
        return vec3(0.0);          // light is behind the surface: nothing, not even a highlight
    }
    vec3 H = normalize(L + V);
    float spec = pow(max(dot(N, H), 0.0), shininess);
    return (k_d * NdotL + k_s * spec) * radiance;
}

void main() {
    vec3 N = normalize(Nrm);
    vec3 V = normalize(camera_pos - P);

    vec3 color = k_a * ambient_color;
    color += blinnPhong(N, normalize(light_dir), V, light_color);

    vec3 toPoint = point_light_pos - P;
    float d = length(toPoint);
    color += blinnPhong(N, toPoint / d, V, point_light_color / (d * d));

    outColor = vec4(color, 1.0);
}
