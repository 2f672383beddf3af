#version 330 core
layout(location = 0) in vec3 objPos;
layout(location = 1) in vec3 objNormal;
uniform mat4 matGeo;
uniform mat4 matVP;
out vec3 v_position;
out vec3 v_normal;

void main()
{
    vec4 world = matGeo * vec4(objPos, 1.0);
    v_position = world.xyz / world.w;
    v_normal = transpose(inverse(mat3(matGeo))) * objNormal;
    gl_Position = matVP * world;
}
