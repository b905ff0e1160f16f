// GLSL ES 3.00 shaders of the avatar (also for the Pi's V3D): the glTF base colour of each
// material (linear factor times the sRGB texture), per-pixel lighting in view space with a
// key, a fill and a rim light and a sky/ground ambient. On an eyeball's material the lid is
// painted: above a line that comes down from above the upper lid to the lower lid as the eye
// closes (avatar.cpp, setLidUniforms), the lid's colour, and a shadow just below it, so a
// closed eye shows no sclera where the mesh's lids leave a gap (at the corners, or the most
// of a large eye whose lid the RBF moves only part of the way).
namespace am::render {

extern const char* const kAvatarVertexShader;
extern const char* const kAvatarFragmentShader;

// Without its #version line: avatar.cpp puts "#version 300 es" and, for
// DeformOn::VertexShader, "#define DEFORM_IN_SHADER" and the weight texture's layout
// (WEIGHT_TEXELS, WEIGHT_VERTICES_PER_ROW) in front. The weight texture holds each vertex's
// row of W (17 floats) in WEIGHT_TEXELS RGBA32F texels, WEIGHT_VERTICES_PER_ROW vertices to a
// row; gl_VertexID is the vertex's index in the buffers (glDrawElements, no base vertex).
const char* const kAvatarVertexShader = R"(
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
uniform mat4 uModelView;
uniform mat4 uProj;
#ifdef DEFORM_IN_SHADER
uniform highp sampler2D uWeights;
uniform vec3 uDv[17];  // avatar mm, head frame, core/features.h order
#endif
out vec3 vViewPos;
out vec3 vNormal;
out vec2 vUv;
out vec3 vHeadPos;
void main() {
    vec3 pos = aPos;
#ifdef DEFORM_IN_SHADER
    ivec2 t = ivec2((gl_VertexID % WEIGHT_VERTICES_PER_ROW) * WEIGHT_TEXELS,
                    gl_VertexID / WEIGHT_VERTICES_PER_ROW);
    for (int k = 0; k < 4; ++k) {
        vec4 w = texelFetch(uWeights, t + ivec2(k, 0), 0);
        pos += w.x * uDv[4 * k] + w.y * uDv[4 * k + 1] + w.z * uDv[4 * k + 2] +
               w.w * uDv[4 * k + 3];
    }
    pos += texelFetch(uWeights, t + ivec2(4, 0), 0).x * uDv[16];
#endif
    vec4 p = uModelView * vec4(pos, 1.0);
    vViewPos = p.xyz;
    vHeadPos = pos;
    vNormal = mat3(uModelView) * aNormal;
    vUv = aUv;
    gl_Position = uProj * p;
}
)";

const char* const kAvatarFragmentShader = R"(#version 300 es
precision highp float;
in vec3 vViewPos;
in vec3 vNormal;
in vec2 vUv;
in vec3 vHeadPos;             // head frame, mm, y down
uniform vec4 uColour;         // linear base colour factor
uniform int uHasTexture;
uniform sampler2D uTexture;   // sRGB base colour
uniform int uEyeball;         // 1: paint the lid (the uniforms below) over this material
uniform float uEyeSplitX;     // head frame x between the eyes: below it eye 0, above eye 1
uniform float uLidY[2];       // head frame y of each eye's lid line
uniform float uLidShadow[2];  // 0 open .. 1 closed: strength of the shadow under the lid
uniform float uLidShadowMm[2];  // how far below the line the shadow fades out
uniform vec3 uLidColour[2];     // linear
out vec4 fragColor;

void main() {
    vec3 n = normalize(vNormal);
    if (!gl_FrontFacing) n = -n;
    vec3 albedo = uColour.rgb;
    if (uHasTexture != 0) albedo *= pow(texture(uTexture, vUv).rgb, vec3(2.2));
    if (uEyeball != 0) {
        int e = vHeadPos.x < uEyeSplitX ? 0 : 1;
        float below = vHeadPos.y - uLidY[e];
        if (below < 0.0)
            albedo = uLidColour[e];
        else
            albedo *= mix(1.0 - 0.85 * uLidShadow[e], 1.0,
                          smoothstep(0.0, uLidShadowMm[e], below));
    }
    vec3 v = normalize(-vViewPos);
    vec3 ambient = mix(vec3(0.10, 0.09, 0.09), vec3(0.22, 0.24, 0.28), 0.5 + 0.5 * n.y);
    vec3 lightDir[3];
    vec3 lightCol[3];
    lightDir[0] = normalize(vec3(-0.45, 0.55, 0.75)); lightCol[0] = vec3(1.00, 0.95, 0.88);
    lightDir[1] = normalize(vec3(0.75, 0.05, 0.55));  lightCol[1] = vec3(0.28, 0.32, 0.40);
    lightDir[2] = normalize(vec3(0.30, 0.60, -0.75)); lightCol[2] = vec3(0.45, 0.45, 0.50);
    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);
    for (int i = 0; i < 3; ++i) {
        float ndl = dot(n, lightDir[i]);
        diffuse += lightCol[i] * max((ndl + 0.25) / 1.25, 0.0);
        vec3 h = normalize(lightDir[i] + v);
        specular += lightCol[i] * 0.12 * pow(max(dot(n, h), 0.0), 18.0) * step(0.0, ndl);
    }
    vec3 color = albedo * (ambient + diffuse) + specular;
    color = color / (1.0 + 0.12 * color);
    fragColor = vec4(pow(color, vec3(1.0 / 2.2)), 1.0);
}
)";

}  // namespace am::render
