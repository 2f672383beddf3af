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

out vec4 frag_color;

void main() {
    vec3 N = normalize(v_normal);
    vec3 L = normalize(light_dir);
    vec3 V = normalize(camera_pos - v_position);

    vec3 ambient = k_a * ambient_color;

    float NdotL = max(dot(N, L), 0.0);
    vec3 diffuse = k_d * NdotL * light_color;

    vec3 R = reflect(-L, N);
    float RdotV = max(dot(R, V), 0.0);
    vec3 specular = k_s * pow(RdotV, shininess) * light_color;

    // point light
    vec3 toLight = point_light_pos - v_position;
    float d = length(toLight);
    vec3 Lp = normalize(point_light_pos);
    vec3 Rp = reflect(-Lp, N);
    vec3 pointDiffuse = k_d * max(dot(N, Lp), 0.0) * point_light_color;
    vec3 pointSpecular = k_s * pow(max(dot(Rp, V), 0.0), shininess) * point_light_color;
    vec3 point = (pointDiffuse + pointSpecular) / (d * d);

    frag_color = vec4(ambient + diffuse + specular + point, 1.0);
}
