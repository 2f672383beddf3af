#version 330 core
// Exercise 5 reference, written to the handout's formulas (handout.md):
//   I = k_d band(N.L) C_L                                        toon-shaded directional light
//     + k_d max(N.L_s, 0) cone(L_s) att(d) C_S                    spot light, diffuse only
//     + (1 - max(N.V, 0))^rim_power C_rim                         rim light (bonus)
//   band(c) = min(floor(4 c), 3) / 3 with c = max(N.L, 0)         levels 0, 1/3, 2/3, 1
//   cone(L_s) = smoothstep(spot_outer, spot_inner, dot(-L_s, spot_dir))
//   att(d) = 1 / (k_c + k_l d + k_q d^2),  d = |spot_pos - p|
// The grader compiles it with this switch:
//   LINEAR_EDGE  the cone's edge is the linear ramp clamp((cos - outer) / (inner - outer), 0, 1) (accepted too)
// The MISTAKE_* switches build the catalogue of known mistakes (assignment.toml, [[mistakes]]): each
// changes exactly one expression, so a mistake program differs from the reference in that alone.
in vec3 v_position;
in vec3 v_normal;

uniform vec3 camera_pos;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 k_d;
uniform vec3 spot_pos;
uniform vec3 spot_dir;
uniform vec3 spot_color;
uniform float spot_inner;
uniform float spot_outer;
uniform float k_c;
uniform float k_l;
uniform float k_q;
uniform vec3 rim_color;
uniform float rim_power;

out vec4 frag_color;

float toon_band(float n_dot_l) {
#ifdef MISTAKE_TOON_UNCLAMPED
    float c = n_dot_l;
#else
    float c = max(n_dot_l, 0.0);
#endif
#if defined(MISTAKE_BANDS_OVER_FOUR)
    return floor(c * 4.0) / 4.0;
#elif defined(MISTAKE_BANDS_THREE)
    return min(floor(c * 3.0), 2.0) / 2.0;
#elif defined(MISTAKE_BANDS_FIVE)
    return min(floor(c * 5.0), 4.0) / 4.0;
#elif defined(MISTAKE_BANDS_SHIFTED)
    return min(floor(c * 4.0) + 1.0, 4.0) / 4.0;
#elif defined(MISTAKE_TOON_SMOOTH)
    return c;
#else
    return min(floor(c * 4.0), 3.0) / 3.0;
#endif
}

float cone(vec3 L) {
#if defined(MISTAKE_SPOT_REVERSED)
    float cos_theta = dot(L, normalize(spot_dir));
#elif defined(MISTAKE_CONE_DEGREES)
    float cos_theta = degrees(acos(dot(-L, normalize(spot_dir))));
#else
    float cos_theta = dot(-L, normalize(spot_dir));
#endif
#if defined(MISTAKE_CONE_RADIANS_OF_COSINES)
    return smoothstep(cos(radians(spot_outer)), cos(radians(spot_inner)), cos_theta);
#elif defined(MISTAKE_CONE_SWAPPED)
    return smoothstep(spot_inner, spot_outer, cos_theta);
#elif defined(MISTAKE_CONE_HARD_OUTER)
    return step(spot_outer, cos_theta);
#elif defined(MISTAKE_CONE_HARD_INNER)
    return step(spot_inner, cos_theta);
#elif defined(LINEAR_EDGE)
    return clamp((cos_theta - spot_outer) / (spot_inner - spot_outer), 0.0, 1.0);
#else
    return smoothstep(spot_outer, spot_inner, cos_theta);
#endif
}

float attenuation(float d) {
#if defined(MISTAKE_ATTENUATION_LINEAR)
    return 1.0 / (k_c + k_l * d + k_q * d);
#elif defined(MISTAKE_ATTENUATION_SQUARED_DISTANCE)
    return 1.0 / (k_c + k_l * d * d + k_q * d * d * d * d);
#elif defined(MISTAKE_ATTENUATION_INVERTED)
    return k_c + k_l * d + k_q * d * d;
#elif defined(MISTAKE_ATTENUATION_MISSING)
    return 1.0;
#else
    return 1.0 / (k_c + k_l * d + k_q * d * d);
#endif
}

void main() {
#ifdef MISTAKE_NO_RENORMALISATION
    vec3 N = v_normal;
#else
    vec3 N = normalize(v_normal);
#endif
#ifdef MISTAKE_RIM_VIEW_REVERSED
    vec3 V = normalize(v_position - camera_pos);
#else
    vec3 V = normalize(camera_pos - v_position);
#endif
    vec3 L = normalize(light_dir);
    vec3 color = k_d * toon_band(dot(N, L)) * light_color;

    vec3 to_spot = spot_pos - v_position;
    float d = length(to_spot);
#ifdef MISTAKE_SPOT_VECTOR_NEGATED
    vec3 L_spot = -to_spot / d;
#else
    vec3 L_spot = to_spot / d;
#endif
#ifdef MISTAKE_SPOT_UNCLAMPED
    float spot_diffuse = dot(N, L_spot);
#else
    float spot_diffuse = max(dot(N, L_spot), 0.0);
#endif
    color += k_d * spot_diffuse * cone(L_spot) * attenuation(d) * spot_color;

#if defined(MISTAKE_RIM_UNCLAMPED)
    float rim = pow(1.0 - dot(N, V), rim_power);
#elif defined(MISTAKE_RIM_NOT_INVERTED)
    float rim = pow(max(dot(N, V), 0.0), rim_power);
#elif defined(MISTAKE_RIM_USES_LIGHT)
    float rim = pow(1.0 - max(dot(N, L), 0.0), rim_power);
#else
    float rim = pow(1.0 - max(dot(N, V), 0.0), rim_power);
#endif
    color += rim * rim_color;
    frag_color = vec4(color, 1.0);
}
