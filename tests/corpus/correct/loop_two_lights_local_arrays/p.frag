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
out vec4 fragColor;

const int NUM_LIGHTS = 2;
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 Ls[NUM_LIGHTS];
    vec3 Cs[NUM_LIGHTS];
    Ls[0] = normalize(light_dir);
    Cs[0] = light_color;
    vec3 toP = point_light_pos - v_position;
    Ls[1] = normalize(toP);
    Cs[1] = point_light_color / dot(toP, toP);
    vec3 c = k_a * ambient_color;
    for (int i = 0; i < NUM_LIGHTS; ++i) {
        vec3 R = reflect(-Ls[i], N);
        c += k_d * max(dot(N, Ls[i]), 0.0) * Cs[i];
        c += k_s * pow(max(dot(R, V), 0.0), shininess) * Cs[i];
    }
    fragColor = vec4(c, 1.0);
}