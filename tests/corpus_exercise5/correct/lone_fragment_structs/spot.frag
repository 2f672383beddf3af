#version 330 core
// Only a fragment shader: the grader adds the starter vertex shader.
in vec3 v_position;
in vec3 v_normal;

uniform vec3 cameraPosition;
uniform vec3 kd;
uniform vec3 lightDir;
uniform vec3 lightColor;
uniform vec3 spotPos;
uniform vec3 spotDir;
uniform vec3 spotColor;
uniform float cosInner;
uniform float cosOuter;
uniform float kc;
uniform float kl;
uniform float kq;
uniform vec3 rimColor;
uniform float rimPower;

out vec4 fragColor;

struct Spot {
    vec3 position;
    vec3 axis;
    vec3 colour;
    float inner;
    float outer;
};

float attenuate(float dist) {
    return 1.0 / (kc + kl * dist + kq * pow(dist, 2.0));
}

vec3 spotlight(Spot s, vec3 p, vec3 n) {
    vec3 towards = s.position - p;
    float dist = length(towards);
    vec3 l = normalize(towards);
    float edge = smoothstep(s.outer, s.inner, dot(s.axis, -l));
    return kd * s.colour * max(dot(n, l), 0.0) * edge * attenuate(dist);
}

float toon(float cosine) {
    float c = clamp(cosine, 0.0, 1.0);
    return min(floor(c * 4.0), 3.0) / 3.0;
}

void main() {
    vec3 n = normalize(v_normal);
    Spot s = Spot(spotPos, normalize(spotDir), spotColor, cosInner, cosOuter);
    vec3 c = kd * lightColor * toon(dot(n, normalize(lightDir)));
    c += spotlight(s, v_position, n);
    float facing = max(dot(n, normalize(cameraPosition - v_position)), 0.0);
    c += pow(1.0 - facing, rimPower) * rimColor;
    fragColor = vec4(c, 1.0);
}
