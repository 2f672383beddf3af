#version 330 core
in vec3 surfacePoint;
in vec4 surfaceNormal;

uniform vec3 camera_pos;
uniform vec3 k_a, k_d, k_s;
uniform float shininess;
uniform vec3 ambient_color;
uniform vec3 light_dir, light_color;
uniform vec3 point_light_pos, point_light_color;

out vec4 outColor; // Blinn-Phong: the half vector instead of the reflection

vec3 shade(vec3 n, vec3 toLight, vec3 toEye, vec3 radiance)
{
    float lambert = max(dot(n, toLight), 0.0);
    vec3 halfway = normalize(toLight + toEye);
    float spec = pow(max(dot(n, halfway), 0.0), shininess);
    return (k_d * lambert + k_s * spec) * radiance;
}

void main()
{
    vec3 n = normalize(surfaceNormal.xyz);
    vec3 toEye = normalize(camera_pos - surfacePoint);
    vec3 rgb = k_a * ambient_color;
    rgb += shade(n, normalize(light_dir), toEye, light_color);
    vec3 delta = point_light_pos - surfacePoint;
    float dist2 = dot(delta, delta);
    rgb += shade(n, delta * inversesqrt(dist2), toEye, point_light_color / dist2);
    outColor = vec4(rgb, 1.0);
}
