#version 330 core
out vec3 v_position;
out vec3 v_normal;
void main() {
    v_position = (gl_ModelViewMatrix * gl_Vertex).xyz;
    v_normal = gl_NormalMatrix * gl_Normal;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
