#version 330 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 a_normal;
uniform mat4 uModelMat;
uniform mat4 uViewMat;
uniform mat4 uProjectionMat;
out vec3 vPos;
out vec3 vNormal;
void main() {
    vec4 w = uModelMat * vec4(aPosition, 1.0);
    vPos = w.xyz;
    vNormal = mat3(uModelMat) * a_normal;
    gl_Position = uProjectionMat * uViewMat * w;
}
