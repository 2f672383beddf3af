#version 330 core
in vec3 v_pos;
in vec3 v_nrm;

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
    vec3 N = normalize(v_nrm);
    vec3 V = normalize(camera_pos - v_pos);

    // 1. ambient
    vec3 ambient = k_a * ambient_color;

    // 2. directional light, diffuse (light_dir is already unit length)
    float NdotL = max(dot(N, light_dir), 0.0);
    vec3 diffuse = k_d * NdotL * light_color;

    // 3. specular (Phong)
    vec3 R = reflect(-light_dir, N);
    float RdotV = max(dot(R, V), 0.0);
    vec3 specular = k_s * pow(RdotV, shininess) * light_color;

    // bonus 2: point light with inverse-square falloff
    vec3 toLight = point_light_pos - v_pos;
    float d = length(toLight);
    vec3 Lp = toLight / d;
    vec3 Cp = point_light_color / (d * d);
    vec3 Rp = reflect(-Lp, N);
    vec3 point = (k_d * max(dot(N, Lp), 0.0) + k_s * pow(max(dot(Rp, V), 0.0), shininess)) * Cp;

    frag_color = vec4(ambient + diffuse + specular + point, 1.0);
}
