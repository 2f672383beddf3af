#version 330 core
// Draws the little sphere that shows where the point light is.
layout(location = 0) in vec3 aPosition;
uniform mat4 matVP;
uniform mat4 matGeo;
out vec3 tint;
void main()
{
    tint = vec3(1.0, 0.9, 0.4);
    gl_Position = matVP * matGeo * vec4(0.1 * aPosition, 1.0);
}
