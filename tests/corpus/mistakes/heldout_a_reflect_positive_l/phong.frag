#version 330 core
// Lab 4 - Phong lighting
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
    vec3 L = normalize(light_dir);

    // ambient
    vec3 ambient = k_a * ambient_color;

    // diffuse
    float ndotl = max(dot(N, L), 0.0);
    vec3 diffuse = k_d * ndotl * light_color;

    // specular
    vec3 R = reflect(L, N);
    float spec = pow(max(dot(R, V), 0.0), shininess);
    vec3 specular = k_s * spec * light_color;

    // point light
    vec3 toLight = point_light_pos - v_position;
    float d = length(toLight);
    vec3 Lp = toLight / d;
    vec3 Cp = point_light_color / (d * d);
    vec3 Rp = reflect(-Lp, N);
    vec3 point = (k_d * max(dot(N, Lp), 0.0) + k_s * pow(max(dot(Rp, V), 0.0), shininess)) * Cp;

    vec3 color = ambient + diffuse + specular + point;
    frag_color = vec4(color, 1.0);
}
