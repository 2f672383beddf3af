#version 330 core
layout (location = 0) in vec3 aPos;
layout (location = 1) in vec3 aNormal;
layout (location = 2) in vec2 aTexCoords;
layout (location = 3) in vec4 aTangent;

uniform mat4 model;
uniform mat4 viewProjection;

out vec3 FragPos;
out vec2 TexCoords;
out vec3 Tw;
out vec3 Bw;
out vec3 Nw;

void main()
{
    FragPos = vec3(model * vec4(aPos, 1.0));
    TexCoords = aTexCoords;
    mat3 m = mat3(model);
    vec3 N = normalize(m * aNormal);
    vec3 T = normalize(m * aTangent.xyz);
    T = normalize(T - dot(T, N) * N);
    Tw = T;
    Bw = cross(N, T) * aTangent.w;
    Nw = N;
    gl_Position = viewProjection * vec4(FragPos, 1.0);
}
