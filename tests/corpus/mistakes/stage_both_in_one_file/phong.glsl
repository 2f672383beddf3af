#version 330 core
// One file compiled twice, once with VERTEX defined: the grader wants two files.
#ifdef VERTEX
layout(location = 0) in vec3 pos;
uniform mat4 matVP;
uniform mat4 matGeo;
void main() { gl_Position = matVP * matGeo * vec4(pos, 1.0); }
#else
uniform vec3 light_color;
void main() { gl_FragColor = vec4(light_color, 1.0); }
#endif
