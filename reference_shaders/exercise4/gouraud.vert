#version 330 core
// The catalogue's per-vertex mistake (assignment.toml, per_vertex_lighting): the handout's formula, as in
// reference.frag, evaluated at the vertices and interpolated (Gouraud shading), as a student who lights in
// the vertex shader does.  BLINN and GATED switch the lobe as in reference.frag.
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;

uniform mat4 matVP;
uniform mat4 matGeo;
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

out vec3 v_color;

vec3 lit(vec3 N, vec3 L, vec3 V, vec3 C) {
#ifdef BLINN
    float s = pow(max(dot(N, normalize(L + V)), 0.0), shininess);
#else
    float s = pow(max(dot(reflect(-L, N), V), 0.0), shininess);
#endif
#ifdef GATED
    s = dot(N, L) <= 0.0 ? 0.0 : s;
#endif
    return (k_d * max(dot(N, L), 0.0) + k_s * s) * C;
}

void main() {
    vec4 world = matGeo * vec4(pos, 1.0);
    vec3 N = normalize(mat3(matGeo) * normal);
    vec3 V = normalize(camera_pos - world.xyz);
    vec3 toPoint = point_light_pos - world.xyz;
    float d = length(toPoint);
    v_color = k_a * ambient_color + lit(N, normalize(light_dir), V, light_color)
            + lit(N, toPoint / d, V, point_light_color / (d * d));
    gl_Position = matVP * world;
}
