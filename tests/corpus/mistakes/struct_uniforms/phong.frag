#version 330 core
in vec3 v_position;
in vec3 v_normal;
struct Material { vec3 ambient; vec3 diffuse; vec3 specular; float shininess; };
struct DirLight { vec3 direction; vec3 color; };
uniform Material material;
uniform DirLight light;
uniform vec3 camera_pos;
uniform vec3 ambient_color;
out vec4 fragColor;
void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 c = material.ambient * ambient_color;
    c += material.diffuse * max(dot(N, light.direction), 0.0) * light.color;
    c += material.specular * pow(max(dot(reflect(-light.direction, N), V), 0.0), material.shininess) * light.color;
    fragColor = vec4(c, 1.0);
}
