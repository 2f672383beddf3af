#version 330 core
// OpenGL-tutorial style: a light struct and per-channel material colours
struct Light {
    vec3 direction;
    vec3 ambient;
    vec3 diffuse;
    vec3 specular;
};

in vec3 v_position;
in vec3 v_normal;

uniform Light light;
uniform vec3 MatAmb;
uniform vec3 MatDif;
uniform vec3 MatSpec;
uniform float shininess;
uniform vec3 camera_pos;
uniform ivec2 size;

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 L = normalize(light.direction);
    vec3 V = normalize(camera_pos - v_position);
    vec3 R = reflect(-L, N);
    vec3 color = MatAmb * light.ambient
               + MatDif * max(dot(N, L), 0.0) * light.diffuse
               + MatSpec * pow(max(dot(R, V), 0.0), shininess) * light.specular;
    if (size.x < 0) color = vec3(0.0);
    frag_color = vec4(color, 1.0);
}
