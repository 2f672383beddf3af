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

struct Light { vec3 L; vec3 C; };
struct Material { vec3 ka; vec3 kd; vec3 ks; float n; };
vec3 shade(Light li, Material m, vec3 N, vec3 V) {
    vec3 R = reflect(-li.L, N);
    return (m.kd * max(dot(N, li.L), 0.0) + m.ks * pow(max(dot(R, V), 0.0), m.n)) * li.C;
}
void main() {
    Material mat = Material(k_a, k_d, k_s, shininess);
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    Light sun = Light(normalize(light_dir), light_color);
    vec3 toP = point_light_pos - v_position;
    float d = length(toP);
    Light bulb = Light(toP / d, point_light_color / (d * d));
    vec3 c = mat.ka * ambient_color + shade(sun, mat, N, V) + shade(bulb, mat, N, V);
    fragColor = vec4(c, 1.0);
}
