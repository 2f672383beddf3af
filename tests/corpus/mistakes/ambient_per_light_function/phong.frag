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

vec3 calcLight(vec3 N, vec3 V, vec3 L, vec3 C) {
    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * max(dot(N, L), 0.0) * C;
    vec3 specular = k_s * pow(max(dot(reflect(-L, N), V), 0.0), shininess) * C;
    return ambient + diffuse + specular;
}
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 result = calcLight(N, V, normalize(light_dir), light_color);
    float d = distance(point_light_pos, v_position);
    result += calcLight(N, V, normalize(point_light_pos - v_position), point_light_color / (d * d));
    fragColor = vec4(result, 1.0);
}
