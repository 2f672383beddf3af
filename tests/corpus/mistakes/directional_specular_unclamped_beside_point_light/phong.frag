#version 330 core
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

vec3 phong(vec3 N, vec3 L, vec3 V, vec3 C, bool clampHighlight) {
    vec3 R = reflect(-L, N);
    float rv = clampHighlight ? max(dot(R, V), 0.0) : dot(R, V);
    return (k_d * max(dot(N, L), 0.0) + k_s * pow(rv, shininess)) * C;
}

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 c = k_a * ambient_color + phong(N, light_dir, V, light_color, false);
    vec3 toPoint = point_light_pos - v_position;
    float d = length(toPoint);
    // the point light's highlight is clamped, the directional one's is not
    c += phong(N, toPoint / d, V, point_light_color / (d * d), true);
    frag_color = vec4(c, 1.0);
}
