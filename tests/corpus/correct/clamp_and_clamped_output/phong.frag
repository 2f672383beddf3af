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

out vec4 outColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);

    vec3 color = k_a * ambient_color;

    float diff = clamp(dot(N, light_dir), 0.0, 1.0);
    float spec = pow(clamp(dot(reflect(-light_dir, N), V), 0.0, 1.0), shininess);
    color += (k_d * diff + k_s * spec) * light_color;

    vec3 Lp = normalize(point_light_pos - v_position);
    float d = distance(point_light_pos, v_position);
    float diffP = clamp(dot(N, Lp), 0.0, 1.0);
    float specP = pow(clamp(dot(reflect(-Lp, N), V), 0.0, 1.0), shininess);
    color += (k_d * diffP + k_s * specP) * point_light_color / (d * d);

    // keep the output in the displayable range
    outColor = vec4(clamp(color, 0.0, 1.0), 1.0);
}
