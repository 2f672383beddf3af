#version 330 core
// Helper functions only: neither a vertex nor a fragment shader.
uniform vec3 light_dir;
vec3 lambert(vec3 n) { return vec3(max(dot(n, normalize(light_dir)), 0.0)); }
