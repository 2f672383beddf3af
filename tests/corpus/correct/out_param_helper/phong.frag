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

void lightTerms(in vec3 N, in vec3 L, in vec3 V, out float diff, out float spec) {
    diff = max(dot(N, L), 0.0);
    vec3 R = reflect(-L, N);
    spec = pow(max(dot(R, V), 0.0), shininess);
}
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    float diff, spec;
    lightTerms(N, light_dir, V, diff, spec);
    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * diff * light_color;
    vec3 specular = k_s * spec * light_color;
    vec3 toLight = point_light_pos - v_position;
    float att = 1.0 / dot(toLight, toLight);
    float pd, ps;
    lightTerms(N, normalize(toLight), V, pd, ps);
    vec3 pointTerm = (k_d * pd + k_s * ps) * point_light_color * att;
    fragColor = vec4(ambient + diffuse + specular + pointTerm, 1.0);
}
