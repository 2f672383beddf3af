#version 120
varying vec3 v_position;
varying vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-light_dir, N);
    vec3 c = k_a * ambient_color
           + k_d * max(dot(N, light_dir), 0.0) * light_color
           + k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    gl_FragColor = vec4(c, 1.0);
}
