#version 330 core
// Exercise 6 reference fragment shader: Blinn-Phong with a diffuse colour map, a specular map and a
// tangent-space normal map (the handout states every formula).  Mistake switches for the catalogue.
in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
in mat3 v_tbn;

uniform vec3 camera_pos;
uniform vec3 light_dir;       // towards the light
uniform vec3 light_color;
uniform vec3 ambient_color;
uniform vec3 k_s;
uniform float shininess;
uniform sampler2D diffuse_map;   // sRGB-encoded colour, bound as raw data (as SHADERed does)
uniform sampler2D specular_map;  // linear data: the specular mask in .r
uniform sampler2D normal_map;    // tangent space, n * 0.5 + 0.5
uniform vec2 uv_scale;           // bonus: the second UV transform
uniform vec2 uv_offset;

out vec4 frag_color;

void main() {
#ifdef NO_UV_TRANSFORM
    vec2 uv = v_uv;
#else
    vec2 uv = v_uv * uv_scale + uv_offset;
#endif
#ifdef MISTAKE_V_FLIPPED
    uv.y = 1.0 - uv.y;
#endif
#ifdef MISTAKE_NOT_DECODED
    vec3 albedo = texture(diffuse_map, uv).rgb;
#elif defined(EXACT_SRGB)
    vec3 c = texture(diffuse_map, uv).rgb;
    vec3 albedo = mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(0.04045, c));
#else
    vec3 albedo = pow(texture(diffuse_map, uv).rgb, vec3(2.2));
#endif
#ifdef MISTAKE_NOT_REMAPPED
    vec3 n = texture(normal_map, uv).rgb;
#else
    vec3 n = texture(normal_map, uv).rgb * 2.0 - 1.0;
#endif
#ifdef MISTAKE_GREEN_FLIPPED
    n.y = -n.y;
#endif
#ifdef MISTAKE_NOT_RENORMALISED
    vec3 N = v_tbn * n;
#elif defined(MISTAKE_NORMAL_MAP_IGNORED)
    vec3 N = normalize(v_normal);
#else
    vec3 N = normalize(v_tbn * n);
#endif
    vec3 L = normalize(light_dir);
    vec3 V = normalize(camera_pos - v_position);
    vec3 H = normalize(L + V);
#ifdef MISTAKE_SPECULAR_DECODED
    float mask = pow(texture(specular_map, uv).r, 2.2);
#else
    float mask = texture(specular_map, uv).r;
#endif
    vec3 ambient = ambient_color * albedo;
    vec3 diffuse = albedo * light_color * max(dot(N, L), 0.0);
    vec3 specular = k_s * mask * light_color * pow(max(dot(N, H), 0.0), shininess);
    frag_color = vec4(ambient + diffuse + specular, 1.0);
}
