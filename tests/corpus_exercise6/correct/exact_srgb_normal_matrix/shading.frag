#version 330 core
in vec3 v_world;
in vec2 v_uv;
in vec3 v_t;
in vec3 v_b;
in vec3 v_n;

uniform vec4 camera_pos;
uniform vec4 light_dir;
uniform vec4 light_color;
uniform vec3 ambient_color;
uniform vec3 k_s;
uniform float shininess;
uniform sampler2D diffuse_map;
uniform sampler2D specular_map;
uniform sampler2D normal_map;
uniform vec2 uv_scale;
uniform vec2 uv_offset;

out vec4 color;

vec3 srgb_to_linear(vec3 c) {
    vec3 low = c / 12.92;
    vec3 high = pow((c + 0.055) / 1.055, vec3(2.4));
    return mix(low, high, step(vec3(0.04045), c));
}

void main() {
    vec2 st = uv_offset + uv_scale * v_uv;
    vec3 kd = srgb_to_linear(texture(diffuse_map, st).rgb);
    vec3 tn = 2.0 * texture(normal_map, st).xyz - vec3(1.0);
    vec3 N = normalize(tn.x * v_t + tn.y * v_b + tn.z * v_n);
    vec3 L = normalize(light_dir.xyz);
    vec3 V = normalize(camera_pos.xyz - v_world);
    vec3 H = normalize(L + V);
    float nl = clamp(dot(N, L), 0.0, 1.0);
    float nh = max(dot(N, H), 0.0);
    vec3 lit = kd * nl + k_s * texture(specular_map, st).r * pow(nh, shininess);
    color = vec4(ambient_color * kd + light_color.rgb * lit, 1.0);
}
