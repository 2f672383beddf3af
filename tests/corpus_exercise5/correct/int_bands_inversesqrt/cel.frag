#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 eyePos;
uniform vec3 diffuseReflectivity;
uniform vec3 light_direction;
uniform vec3 light_intensity;
uniform vec3 spot_position;
uniform vec3 spot_direction;
uniform vec3 spot_intensity;
uniform float inner_cutoff;
uniform float outer_cutoff;
uniform float att_constant;
uniform float att_linear;
uniform float att_quadratic;
uniform vec3 rim_colour;
uniform float rim_exponent;

out vec4 frag;

const int BANDS = 4;

void main() {
    vec3 n = v_normal * inversesqrt(dot(v_normal, v_normal));

    float lambert = max(dot(n, normalize(light_direction)), 0.0);
    int band = min(int(lambert * float(BANDS)), BANDS - 1);
    vec3 c = diffuseReflectivity * light_intensity * (float(band) / float(BANDS - 1));

    vec3 toSpot = spot_position - v_position;
    float r2 = dot(toSpot, toSpot);
    float r = sqrt(r2);
    vec3 l = toSpot * inversesqrt(r2);
    float t = clamp((dot(-l, spot_direction) - outer_cutoff) / (inner_cutoff - outer_cutoff), 0.0, 1.0);
    float cone = t * t * (3.0 - 2.0 * t);
    c += diffuseReflectivity * spot_intensity * max(dot(n, l), 0.0) * cone
         / (att_constant + att_linear * r + att_quadratic * r2);

    float nv = clamp(dot(n, normalize(eyePos - v_position)), 0.0, 1.0);
    c += rim_colour * exp(rim_exponent * log(1.0 - nv));
    frag = vec4(c, 1.0);
}
