#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

out vec4 frag_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 l = normalize(light_dir);
    vec3 v = normalize(camera_pos - v_position);
    vec3 r = reflect(-l, n);

    vec3 ambientLight = 0.15 * light_color;
    vec3 diffuseLight = max(dot(n, l), 0.0) * light_color;
    vec3 specularLight = k_s * pow(max(dot(r, v), 0.0), shininess) * light_color;

    // every light term tinted by the surface colour
    frag_color = vec4(k_d * (ambientLight + diffuseLight + specularLight), 1.0);
}
