#version 330 core
// Exercise 4 reference, written to the handout's formulas:
//   I = k_a (x) A + [k_d max(N.L, 0) + k_s max(R.V, 0)^alpha] (x) C_L
// plus a point light whose colour is scaled by 1/d^2.  The grader compiles it with these switches:
//   BLINN  the specular lobe uses max(N.H, 0)^alpha with H = normalize(L + V) (bonus 1)
//   GATED  the specular lobe is switched off where N.L <= 0 (the textbook form; accepted too)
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

float specular_lobe(vec3 N, vec3 L, vec3 V) {
#ifdef BLINN
    vec3 H = normalize(L + V);
    float s = pow(max(dot(N, H), 0.0), shininess);
#else
    vec3 R = reflect(-L, N);
    float s = pow(max(dot(R, V), 0.0), shininess);
#endif
#ifdef GATED
    if (dot(N, L) <= 0.0) {
        s = 0.0;
    }
#endif
    return s;
}

vec3 direct_light(vec3 N, vec3 L, vec3 V, vec3 C) {
    return (k_d * max(dot(N, L), 0.0) + k_s * specular_lobe(N, L, V)) * C;
}

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 color = k_a * ambient_color;
    color += direct_light(N, normalize(light_dir), V, light_color);
    float d = distance(point_light_pos, v_position);
    vec3 L_point = (point_light_pos - v_position) / d;
    color += direct_light(N, L_point, V, point_light_color / (d * d));
    frag_color = vec4(color, 1.0);
}
