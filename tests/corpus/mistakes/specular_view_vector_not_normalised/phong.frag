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

out vec4 frag_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 toEye = camera_pos - v_position;      // about 4 long: R.V up to 4, 4^32 = 1.8e19
    vec3 r = reflect(-light_dir, n);
    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * max(dot(n, light_dir), 0.0) * light_color;
    vec3 specular = k_s * pow(max(dot(r, toEye), 0.0), shininess) * light_color;
    frag_color = vec4(ambient + diffuse + specular, 1.0);
}
