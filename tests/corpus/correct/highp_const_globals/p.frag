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

precision highp float;
const float EPSILON = 1e-4;
const vec3 BLACK = vec3(0.0);
highp vec3 lobe(highp vec3 N, highp vec3 L, highp vec3 V) { return vec3(pow(max(dot(reflect(-L, N), V), 0.0), shininess)); }
void main() {
    highp vec3 N = normalize(v_normal);
    highp vec3 V = normalize(camera_pos - v_position);
    highp vec3 L = normalize(light_dir);
    highp vec3 c = BLACK + k_a * ambient_color + (k_d * max(dot(N, L), 0.0) + k_s * lobe(N, L, V)) * light_color;
    highp vec3 toP = point_light_pos - v_position;
    highp float d2 = max(dot(toP, toP), EPSILON);
    highp vec3 Lp = toP * inversesqrt(d2);
    c += (k_d * max(dot(N, Lp), 0.0) + k_s * lobe(N, Lp, V)) * point_light_color / d2;
    fragColor = vec4(c, 1.0);
}