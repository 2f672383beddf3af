#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 texCoord;
layout(location = 3) in vec4 aTangent;

uniform mat4 matGeo;
uniform mat4 matView;
uniform mat4 matProj;

out vec2 f_uv;
out vec3 f_pos;
out mat3 f_tbn;

void main() {
    mat3 m = mat3(matGeo);
    vec3 n = normalize(m * aNormal);
    vec3 t = normalize(m * aTangent.xyz - dot(m * aTangent.xyz, n) * n);
    f_tbn = mat3(t, cross(n, t) * aTangent.w, n);
    f_uv = texCoord;
    vec4 w = matGeo * vec4(position, 1.0);
    f_pos = w.xyz;
    gl_Position = matProj * matView * w;
}
