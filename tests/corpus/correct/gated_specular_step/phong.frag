#version 330 core
// only a fragment shader: the assignment's starter vertex shader provides v_position and v_normal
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

out vec4 outColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    float NdotL = dot(N, light_dir);

    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = k_d * max(NdotL, 0.0) * light_color;
    // step(0, N.L) is 1 on the lit side and 0 on the far side: no highlight leaks through
    float lit = step(0.0, NdotL);
    vec3 specular = lit * k_s * pow(max(dot(reflect(-light_dir, N), V), 0.0), shininess) * light_color;

    outColor = vec4(ambient + diffuse + specular, 1.0);
}
