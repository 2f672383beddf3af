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

struct Light { vec4 position; vec3 color; };
void main() {
    Light lights[2] = Light[2](Light(vec4(light_dir, 0.0), light_color), Light(vec4(point_light_pos, 1.0), point_light_color));
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 c = k_a * ambient_color;
    for (int i = 0; i < 2; i++) {
        vec3 toL = lights[i].position.xyz - v_position * lights[i].position.w;
        float att = lights[i].position.w == 0.0 ? 1.0 : 1.0 / dot(toL, toL);
        vec3 L = normalize(toL);
        vec3 R = reflect(-L, N);
        c += (k_d * max(dot(N, L), 0.0) + k_s * pow(max(dot(R, V), 0.0), shininess)) * lights[i].color * att;
    }
    fragColor = vec4(c, 1.0);
}