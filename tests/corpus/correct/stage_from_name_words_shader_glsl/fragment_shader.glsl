#version 330 core
in vec3 v_position;
in vec3 v_normal;
out vec4 FragColor;

uniform vec3 camera_pos;
uniform vec3 ambient_color;
uniform vec3 light_dir;
uniform vec3 light_color;
uniform vec3 point_light_pos;
uniform vec3 point_light_color;
uniform vec3 k_a;
uniform vec3 k_d;
uniform vec3 k_s;
uniform float shininess;

vec3 phong(vec3 N, vec3 L, vec3 V, vec3 C)
{
    float diff = max(dot(N, L), 0.0);
    float spec = pow(max(dot(V, reflect(-L, N)), 0.0), shininess);
    return C * (k_d * diff + k_s * spec);
}

void main()
{
    vec3 N = normalize(v_normal);
    vec3 V = normalize(camera_pos - v_position);
    vec3 result = ambient_color * k_a + phong(N, normalize(light_dir), V, light_color);
    vec3 toLight = point_light_pos - v_position;
    float r = length(toLight);
    result += phong(N, toLight / r, V, point_light_color) / (r * r);
    FragColor = vec4(result, 1.0);
}
