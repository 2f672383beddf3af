cbuffer cbPerFrame : register(b0)
{
    float3 lightDir;
    float3 lightColor;
};
struct PSInput { float4 pos : SV_POSITION; float3 normal : NORMAL; };
float4 main(PSInput pin) : SV_TARGET
{
    float3 n = normalize(pin.normal);
    return float4(lightColor * max(dot(n, normalize(lightDir)), 0.0), 1.0);
}
