#version 330 core
// Exercise 4: I use the starter vertex shader from the assignment page,
// which gives me the world-space position and the (unnormalised) world-space normal.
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

    vec3 L = normalize(light_dir);
    vec3 R = reflect(-L, N);
    vec3 directional = (k_d * max(dot(N, L), 0.0) + k_s * pow(max(dot(R, V), 0.0), shininess)) * light_color;

    float d = distance(point_light_pos, v_position);
    vec3 Lp = normalize(point_light_pos - v_position);
    vec3 Rp = reflect(-Lp, N);
    vec3 point = (k_d * max(dot(N, Lp), 0.0) + k_s * pow(max(dot(Rp, V), 0.0), shininess))
               * point_light_color / (d * d);

    frag_color = vec4(ambient + directional + point, 1.0);
}
