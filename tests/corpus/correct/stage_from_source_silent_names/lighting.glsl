#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 k_a;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 point_light_pos;
uniform vec3 point_light_color;

layout(location = 0) out vec4 pixel;

void main()
{
    vec3 N = normalize(v_normal);
    vec3 E = normalize(camera_pos - v_position);

    vec3 sum = k_a * ambient_color;

    vec3 L = normalize(light_dir);
    vec3 R = 2.0 * dot(N, L) * N - L;
    sum += light_color * (k_d * max(0.0, dot(N, L)) + k_s * pow(max(0.0, dot(R, E)), shininess));

    vec3 P = point_light_pos - v_position;
    float falloff = 1.0 / dot(P, P);
    L = normalize(P);
    R = 2.0 * dot(N, L) * N - L;
    sum += falloff * point_light_color * (k_d * max(0.0, dot(N, L)) + k_s * pow(max(0.0, dot(R, E)), shininess));

    pixel = vec4(sum, 1.0);
}
