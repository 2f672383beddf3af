#version 330 core
in vec3 v_position;
in vec3 v_normal;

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

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 result = k_a * ambient_color
                + (k_d * max(dot(N, light_dir), 0.0) + k_s * pow(max(dot(R, V), 0.0), shininess)) * light_color;

    vec3 Lvec = point_light_pos - v_position;
    float dist2 = dot(Lvec, Lvec);
    // soften the falloff near the light
    float attenuation = 1.0 / (dist2 + 0.1);
    vec3 L = normalize(Lvec);
    vec3 Rp = reflect(-L, N);
    result += (k_d * max(dot(N, L), 0.0) + k_s * pow(max(dot(Rp, V), 0.0), shininess)) * point_light_color * attenuation;
    frag_color = vec4(result, 1.0);
}
