#version 330 core
in vec4 vWorld;
in vec3 vN;

uniform vec4 CameraPosition3;
uniform vec4 k_d;
uniform vec4 light_dir;
uniform vec4 light_color;
uniform vec4 spot_pos;
uniform vec4 spot_dir;
uniform vec4 spot_color;
uniform float spot_inner;
uniform float spot_outer;
uniform float k_c;
uniform float k_l;
uniform float k_q;
uniform vec4 rim_color;
uniform float rim_power;

out vec4 result;

void main() {
    vec3 N = normalize(vN);
    vec3 P = vWorld.xyz;

    float cosine = max(dot(N, normalize(light_dir.xyz)), 0.0);
    vec3 toon = k_d.rgb * light_color.rgb * (min(floor(cosine * 4.0), 3.0) / 3.0);

    vec3 Lvec = spot_pos.xyz - P;
    float dd = dot(Lvec, Lvec);
    float d = sqrt(dd);
    vec3 L = Lvec / d;
    float cone = smoothstep(spot_outer, spot_inner, -dot(L, spot_dir.xyz));
    float att = 1.0 / (k_c + k_l * d + k_q * dd);
    vec3 spot = k_d.rgb * spot_color.rgb * max(dot(N, L), 0.0) * cone * att;

    vec3 V = normalize(CameraPosition3.xyz - P);
    vec3 rim = rim_color.rgb * pow(1.0 - max(dot(V, N), 0.0), rim_power);
    result = vec4(toon + spot + rim, 1.0);
}
