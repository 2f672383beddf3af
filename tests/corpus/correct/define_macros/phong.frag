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

#define SATURATE(x) clamp((x), 0.0, 1.0)
#define AMBIENT (k_a * ambient_color)
#define INV_SQ(d) (1.0 / ((d) * (d)))
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 col = AMBIENT;
    col += k_d * SATURATE(dot(N, light_dir)) * light_color;
    col += k_s * pow(SATURATE(dot(R, V)), shininess) * light_color;
    vec3 Lp = normalize(point_light_pos - v_position);
    vec3 Cp = point_light_color * INV_SQ(length(point_light_pos - v_position));
    col += (k_d * SATURATE(dot(N, Lp)) + k_s * pow(SATURATE(dot(reflect(-Lp, N), V)), shininess)) * Cp;
    fragColor = vec4(col, 1.0);
}
