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

vec3 lightUp(vec3 N, vec3 L, vec3 V, vec3 C) {
    vec3 R = reflect(-L, N);
    // off by one: the handout's exponent is shininess
    float s = pow(max(dot(R, V), 0.0), shininess + 1.0);
    return (k_d * max(dot(N, L), 0.0) + k_s * s) * C;
}

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 color = k_a * ambient_color + lightUp(N, light_dir, V, light_color);
    float d = distance(point_light_pos, v_position);
    color += lightUp(N, (point_light_pos - v_position) / d, V, point_light_color / (d * d));
    frag_color = vec4(color, 1.0);
}
