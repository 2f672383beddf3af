#version 330 core
// Exercise 4 reference, written to the handout's formulas:
//   I = k_a (x) A + [k_d max(N.L, 0) + k_s max(R.V, 0)^alpha] (x) C_L
// plus a point light whose colour is scaled by 1/d^2.  The grader compiles it with these switches:
//   BLINN  the specular lobe uses max(N.H, 0)^alpha with H = normalize(L + V) (bonus 1)
//   GATED  the specular lobe is switched off where N.L <= 0 (the textbook form; accepted too)
// The MISTAKE_* switches build the catalogue of known mistakes (assignment.toml, [[mistakes]]): each
// changes exactly one expression, so a mistake program differs from the reference in that alone.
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
#if defined(MISTAKE_H_UNNORMALISED)
    vec3 H = L + V;
#elif defined(MISTAKE_H_HALVED)
    vec3 H = (L + V) / 2.0;
#else
    vec3 H = normalize(L + V);
#endif
    float s = pow(max(dot(N, H), 0.0), shininess);
#else
#ifdef MISTAKE_REFLECT_SIGN
    vec3 R = reflect(L, N);
#else
    vec3 R = reflect(-L, N);
#endif
#ifdef MISTAKE_UNCLAMPED_RV
    float s = pow(dot(R, V), shininess);
#else
    float s = pow(max(dot(R, V), 0.0), shininess);
#endif
#endif
#ifdef GATED
    if (dot(N, L) <= 0.0) {
        s = 0.0;
    }
#endif
    return s;
}

vec3 direct_light(vec3 N, vec3 L, vec3 V, vec3 C) {
#ifdef MISTAKE_UNCLAMPED_NL
    float diffuse = dot(N, L);
#else
    float diffuse = max(dot(N, L), 0.0);
#endif
#if defined(MISTAKE_SPECULAR_KD)
    vec3 specular = k_d * specular_lobe(N, L, V);
#elif defined(MISTAKE_SPECULAR_NO_KS)
    vec3 specular = vec3(specular_lobe(N, L, V));
#elif defined(MISTAKE_SPECULAR_KS_KD)
    vec3 specular = k_s * k_d * specular_lobe(N, L, V);
#else
    vec3 specular = k_s * specular_lobe(N, L, V);
#endif
    return (k_d * diffuse + specular) * C;
}

void main() {
#ifdef MISTAKE_NO_RENORMALISATION
    vec3 N = v_normal;
#else
    vec3 N = normalize(v_normal);
#endif
#if defined(MISTAKE_VIEW_CONSTANT)
    vec3 V = vec3(0.0, 0.0, 1.0);
#elif defined(MISTAKE_CAMERA_IGNORED)
    vec3 V = normalize(-v_position);
#else
    vec3 V = normalize(camera_pos - v_position);
#endif
#if defined(MISTAKE_AMBIENT_MISSING)
    vec3 color = vec3(0.0);
#elif defined(MISTAKE_AMBIENT_NO_KA)
    vec3 color = ambient_color;
#elif defined(MISTAKE_AMBIENT_KD)
    vec3 color = k_d * ambient_color;
#elif defined(MISTAKE_AMBIENT_TIMES_LIGHT)
    vec3 color = k_a * ambient_color * light_color;
#else
    vec3 color = k_a * ambient_color;
#endif
#ifdef MISTAKE_LIGHT_NEGATED
    color += direct_light(N, -normalize(light_dir), V, light_color);
#else
    color += direct_light(N, normalize(light_dir), V, light_color);
#endif
    float d = distance(point_light_pos, v_position);
#ifdef MISTAKE_POINT_NEGATED
    vec3 L_point = (v_position - point_light_pos) / d;
#else
    vec3 L_point = (point_light_pos - v_position) / d;
#endif
#if defined(MISTAKE_FALLOFF_LINEAR)
    vec3 C_point = point_light_color / d;
#elif defined(MISTAKE_FALLOFF_NONE)
    vec3 C_point = point_light_color;
#else
    vec3 C_point = point_light_color / (d * d);
#endif
#ifdef MISTAKE_UNCLAMPED_RV
    // pow() of a negative base is NaN even for a light of colour 0: a student's NaN comes only from the
    // lights they wrote, so a point light that is off must add none.
    bool point_on = point_light_color != vec3(0.0);
#else
    bool point_on = true;
#endif
    if (point_on) {
#ifdef MISTAKE_POINT_NO_SPECULAR
        color += k_d * max(dot(N, L_point), 0.0) * C_point;
#else
        color += direct_light(N, L_point, V, C_point);
#endif
    }
    frag_color = vec4(color, 1.0);
}
