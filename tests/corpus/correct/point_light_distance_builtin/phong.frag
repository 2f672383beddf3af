#version 330 core
in vec3 v_position;
in vec3 v_normal;

uniform vec3 cameraPosition;
uniform vec3 ambientLight;
uniform vec3 ambientReflectivity;
uniform vec3 lightDirection;
uniform vec3 lightIntensity;
uniform vec3 diffuseReflectivity;
uniform vec3 specularReflectivity;
uniform float specularExponent;
uniform vec3 pointLightPosition;
uniform vec3 pointLightIntensity;

out vec4 fragColor;

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(cameraPosition - v_position);

    vec3 ambient = ambientReflectivity * ambientLight;

    vec3 L = normalize(lightDirection);
    vec3 H = normalize(L + V);
    vec3 sun = (diffuseReflectivity * max(dot(N, L), 0.0)
              + specularReflectivity * pow(max(dot(N, H), 0.0), specularExponent)) * lightIntensity;

    // the handout: "use the built-in distance function", intensity / distance^2
    float dist = distance(v_position, pointLightPosition);
    vec3 Lp = normalize(pointLightPosition - v_position);
    vec3 Hp = normalize(Lp + V);
    vec3 radiance = pointLightIntensity * (1.0 / (dist * dist));
    vec3 bulb = (diffuseReflectivity * max(dot(N, Lp), 0.0)
               + specularReflectivity * pow(max(dot(N, Hp), 0.0), specularExponent)) * radiance;

    fragColor = vec4(ambient + sun + bulb, 1.0);
}
