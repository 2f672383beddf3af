#version 330 core
in vec2 f_uv;
in vec3 f_pos;
in mat3 f_tbn;

uniform vec3 cameraPos;
uniform vec3 light_direction;
uniform vec3 C_L;
uniform vec3 ambientColor;
uniform vec3 ks;
uniform float shininess;
uniform sampler2D albedoMap;
uniform sampler2D specMap;
uniform sampler2D bumpMap;

out vec4 outColor;

void main() {
    vec3 base = texture(albedoMap, f_uv).rgb;
    base = pow(base, vec3(2.2));
    vec3 N = normalize(f_tbn * (texture(bumpMap, f_uv).rgb * 2.0 - 1.0));
    vec3 L = normalize(light_direction);
    vec3 H = normalize(L + normalize(cameraPos - f_pos));
    vec3 c = ambientColor * base;
    c += C_L * base * max(0.0, dot(N, L));
    c += C_L * ks * texture(specMap, f_uv).r * pow(max(0.0, dot(N, H)), shininess);
    outColor = vec4(c, 1.0);
}
