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

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 toP = point_light_pos - v_position;
    vec3 dirs[2] = vec3[2](normalize(light_dir), normalize(toP));
    vec3 cols[2] = vec3[2](light_color, point_light_color / dot(toP, toP));
    vec3 c = k_a * ambient_color;
    for (int i = 0; i < 2; ++i) {
        float nl = max(dot(N, dirs[i]), 0.0);
        float rv = max(dot(reflect(-dirs[i], N), V), 0.0);
        c += (k_d * nl + k_s * pow(rv, shininess)) * cols[i];
    }
    fragColor = vec4(c, 1.0);
}
