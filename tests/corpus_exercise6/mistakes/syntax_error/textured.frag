#version 330 core
in vec3 v_position;
in vec2 v_uv;
in mat3 v_tbn;

uniform vec3 camera_pos;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 ambient_color;
uniform vec3 k_s;
uniform float shininess;
uniform sampler2D diffuse_map;
uniform sampler2D specular_map;
uniform sampler2D normal_map;
uniform vec2 uv_scale;
uniform vec2 uv_offset;

out vec4 frag_color;

void main() {
    vec2 uv = v_uv * uv_scale + uv_offset;
    vec3 albedo = pow(texture(diffuse_map, uv).rgb, vec3(2.2));
    vec3 n = texture(normal_map, uv).rgb * 2.0 - 1.0;
    vec3 N = normalize(v_tbn * n);
    vec3 L = normalize(light_dir);
    vec3 V = normalize(camera_pos - v_position);
    vec3 H = normalize(L + V)
    float mask = texture(specular_map, uv).r;
    vec3 ambient = ambient_color * albedo;
    vec3 diffuse = albedo * light_color * max(dot(N, L), 0.0);
    vec3 specular = k_s * mask * light_color * pow(max(dot(N, H), 0.0), shininess);
    frag_color = vec4(ambient + diffuse + specular, 1.0);
}
