#version 330 core
in vec3 world_pos;
in vec3 world_normal;

uniform vec3 uSpotPos;
uniform vec3 uSpotDir;
uniform vec3 uSpotColor;
uniform float uSpotInner;
uniform float uSpotOuter;
uniform float u_kc;
uniform float u_kl;
uniform float u_kq;
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform vec3 uKd;
uniform vec3 uCameraPos;
uniform vec3 uRimColor;
uniform float uRimPower;

out vec4 fragColour;

float hermite(float edge0, float edge1, float x) {
    float t = clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

void main() {
    vec3 n = normalize(world_normal);

    // four toon bands from three steps: 0, 1/3, 2/3, 1
    float c = max(dot(n, normalize(u_light_dir)), 0.0);
    float bands = (step(0.25, c) + step(0.5, c) + step(0.75, c)) / 3.0;
    vec3 colour = bands * uKd * u_light_color;

    vec3 toLight = uSpotPos - world_pos;
    float dist = length(toLight);
    vec3 l = toLight / dist;
    float spot = hermite(uSpotOuter, uSpotInner, dot(normalize(world_pos - uSpotPos), uSpotDir));
    float falloff = 1.0 / (u_kc + dist * (u_kl + u_kq * dist));
    colour += uKd * uSpotColor * (max(dot(l, n), 0.0) * spot * falloff);

    vec3 e = normalize(uCameraPos - world_pos);
    colour += uRimColor * pow(clamp(1.0 - dot(n, e), 0.0, 1.0), uRimPower);
    fragColour = vec4(colour, 1.0);
}
