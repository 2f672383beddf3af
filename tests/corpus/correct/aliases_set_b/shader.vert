#version 330 core
in vec3 vertexPosition;
in vec3 vertexNormal;
uniform mat4 matModel;
uniform mat4 view;
uniform mat4 projection;
out vec3 P;
out vec3 Nw;
void main() {
    vec4 w = matModel * vec4(vertexPosition, 1.0);
    P = w.xyz;
    Nw = mat3(matModel) * vertexNormal;
    gl_Position = projection * view * w;
}
