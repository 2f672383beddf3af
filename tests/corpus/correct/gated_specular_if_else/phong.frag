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

out vec4 outColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 L = normalize(light_dir);
    vec3 V = normalize(camera_pos - v_position);

    vec3 ambient = k_a * ambient_color;
    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);

    float NdotL = dot(N, L);
    if (NdotL > 0.0) {
        diffuse = k_d * NdotL * light_color;
        vec3 R = reflect(-L, N);
        specular = k_s * pow(max(dot(R, V), 0.0), shininess) * light_color;
    } else {
        // facing away from the light: no diffuse and no highlight
        diffuse = vec3(0.0);
        specular = vec3(0.0);
    }

    outColor = vec4(ambient + diffuse + specular, 1.0);
}
