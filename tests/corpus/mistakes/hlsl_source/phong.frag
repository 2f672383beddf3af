cbuffer cbPerFrame : register(b0)
{
	float3 cameraPos;
	float3 lightDir;
	float3 lightColor;
	float3 ambientColor;
	float3 ka;
	float3 kd;
	float3 ks;
	float shininess;
};

struct PSInput
{
	float4 Position : SV_POSITION;
	float3 WorldPos : POSITION;
	float3 Normal : NORMAL;
};

float4 main(PSInput pin) : SV_Target
{
	float3 N = normalize(pin.Normal);
	float3 V = normalize(cameraPos - pin.WorldPos);
	float3 R = reflect(-lightDir, N);
	float3 color = ka * ambientColor
		+ kd * saturate(dot(N, lightDir)) * lightColor
		+ ks * pow(saturate(dot(R, V)), shininess) * lightColor;
	return float4(color, 1.0f);
}
