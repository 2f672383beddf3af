#version 330 core
// Exercise 6 starter fragment shader: the interface, declared for you (not graded as it is).
in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;

uniform vec3 camera_pos;
uniform vec3 light_dir;       // towards the light
uniform vec3 light_color;
uniform vec3 ambient_color;
uniform vec3 k_s;
uniform float shininess;
uniform sampler2D diffuse_map;   // sRGB-encoded colour: decode it with pow(c, vec3(2.2))
uniform sampler2D specular_map;  // linear data: the specular mask is its red channel
uniform sampler2D normal_map;    // tangent space, stored as n * 0.5 + 0.5

out vec4 frag_color;

void main() {
    vec3 albedo = texture(diffuse_map, v_uv).rgb;
    frag_color = vec4(albedo, 1.0);
}
