#version 330 core
layout (location = 0) in vec3 aPos;
layout (location = 1) in vec3 aNormal;

out vec3 FragPos;
out vec3 Normal;

uniform mat4 matGeo;
uniform mat4 matVP;

void main()
{
    FragPos = vec3(matGeo * vec4(aPos, 1.0));
    Normal = mat3(matGeo) * aNormal;
    gl_Position = matVP * vec4(FragPos, 1.0);
}
