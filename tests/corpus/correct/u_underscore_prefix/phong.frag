#version 330 core
in vec3 v_world_pos;
in vec3 v_world_normal;

uniform vec3 u_camera_pos;
uniform vec3 u_ambient_color;
uniform vec3 u_k_a;
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform vec3 u_k_d;
uniform vec3 u_k_s;
uniform float u_shininess;
uniform vec3 u_point_light_pos;
uniform vec3 u_point_light_color;

out vec4 out_color;

vec3 phong(vec3 n, vec3 l, vec3 v, vec3 c) {
    float diff = max(dot(n, l), 0.0);
    float spec = pow(max(dot(reflect(-l, n), v), 0.0), u_shininess);
    return (u_k_d * diff + u_k_s * spec) * c;
}

void main() {
    vec3 n = normalize(v_world_normal);
    vec3 v = normalize(u_camera_pos - v_world_pos);

    vec3 c = u_k_a * u_ambient_color;
    c += phong(n, u_light_dir, v, u_light_color);

    float d = distance(u_point_light_pos, v_world_pos);
    vec3 l = normalize(u_point_light_pos - v_world_pos);
    c += phong(n, l, v, u_point_light_color / pow(d, 2.0));

    out_color = vec4(c, 1.0);
}
