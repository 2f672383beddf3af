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

    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * max(dot(N, light_dir), 0.0) * light_color;
    vec3 specular = k_s * pow(max(dot(reflect(-light_dir, N), V), 0.0), shininess) * light_color;

    vec3 Lp = point_light_pos - v_position;
    float d = length(Lp);
    Lp /= d;
    float attenuation = 1.0 / (d * d);
    vec3 point = attenuation * point_light_color
               * (k_d * max(dot(N, Lp), 0.0) + k_s * pow(max(dot(reflect(-Lp, N), V), 0.0), shininess));

    frag_color = vec4(ambient + diffuse + specular + point, 1.0);
}
