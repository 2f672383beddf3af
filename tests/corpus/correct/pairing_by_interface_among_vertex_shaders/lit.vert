#version 330 core
// One vertex shader for both lighting models: world-space position and normal.
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;

uniform mat4 matVP;
uniform mat4 matGeo;

out vec3 surfacePoint;
out vec3 surfaceNormal;

void main()
{
    vec4 p = matGeo * vec4(aPosition, 1.0);
    surfacePoint = p.xyz;
    surfaceNormal = mat3(matGeo) * aNormal;
    gl_Position = matVP * p;
}
