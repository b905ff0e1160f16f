// GLSL ES 3.00 shaders of the avatar (also for the Pi's V3D): per-pixel lighting in view
// space with a key, a fill and a rim light and a sky/ground ambient; material weights per
// vertex (skin, hair, lips, teeth, other); eyeballs coloured procedurally with the lid drawn
// as skin above a moving edge; the hair shell cut at a plane with a wavy fringe.
namespace am::render {

extern const char* const kAvatarVertexShader;
extern const char* const kAvatarFragmentShader;
extern const char* const kPreparedVertexShader;
extern const char* const kPreparedFragmentShader;

const char* const kAvatarVertexShader = R"(#version 300 es
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec4 aMat;
uniform mat4 uModelView;
uniform mat4 uProj;
out vec3 vViewPos;
out vec3 vNormal;
out vec3 vHeadPos;
out vec4 vMat;
void main() {
    vec4 p = uModelView * vec4(aPos, 1.0);
    vViewPos = p.xyz;
    vNormal = mat3(uModelView) * aNormal;
    vHeadPos = aPos;
    vMat = aMat;
    gl_Position = uProj * p;
}
)";

const char* const kAvatarFragmentShader = R"(#version 300 es
precision highp float;
in vec3 vViewPos;
in vec3 vNormal;
in vec3 vHeadPos;
in vec4 vMat;
uniform int uMode;            // 0 surface, 1 eyeball, 2 hair shell
uniform vec3 uSkin;
uniform vec3 uHair;
uniform vec3 uLips;
uniform vec3 uTeeth;
uniform vec3 uOther;
uniform vec3 uIris;
uniform vec2 uSpec;           // strength, shininess
uniform float uOcclusion;     // 1 open surfaces, lower inside the mouth
uniform vec3 uEyeCentre[2];
uniform vec3 uEyeRadii;
uniform float uLidY[2];
uniform vec4 uHairPlane;
out vec4 fragColor;

vec3 lin(vec3 c) { return pow(max(c, vec3(0.0)), vec3(2.2)); }

void main() {
    vec3 n = normalize(vNormal);
    vec3 albedo;
    float spec = uSpec.x;
    float shininess = uSpec.y;
    if (uMode == 2) {
        float fringe = 2.5 * sin(vHeadPos.x * 0.09 + 0.5) + 0.8 * sin(vHeadPos.x * 0.23);
        if (dot(uHairPlane.xyz, vHeadPos) < uHairPlane.w + fringe) discard;
        float strands = 0.9 + 0.1 * sin(vHeadPos.x * 1.9 + vHeadPos.z * 0.7 + vHeadPos.y * 0.3);
        albedo = lin(uHair) * strands;
    } else if (uMode == 1) {
        int e = vHeadPos.x < 0.5 * (uEyeCentre[0].x + uEyeCentre[1].x) ? 0 : 1;
        vec3 rel = vHeadPos - uEyeCentre[e];
        vec3 u = normalize(rel / uEyeRadii);
        float r = length(u.xy);          // 0 at the front pole
        float front = step(0.0, -u.z);   // the half that faces the camera
        float aa = 0.02;
        float irisMask = front * (1.0 - smoothstep(0.40 - aa, 0.40 + aa, r));
        float pupilMask = front * (1.0 - smoothstep(0.16 - aa, 0.16 + aa, r));
        vec3 sclera = vec3(0.80, 0.78, 0.75);
        vec3 iris = lin(uIris) * (0.85 + 0.25 * sin(atan(u.y, u.x) * 23.0)) *
                    mix(1.0, 0.45, smoothstep(0.30, 0.40, r));
        albedo = mix(mix(sclera, iris, irisMask), vec3(0.01), pupilMask);
        spec = 0.7;
        shininess = 80.0;
        float lid = uLidY[e];
        if (rel.y < lid) {
            albedo = lin(uSkin);
            spec = 0.08;
            shininess = 16.0;
        } else {
            albedo *= mix(0.15, 1.0, smoothstep(lid, lid + 1.2, rel.y));  // lashes, lid shadow
        }
    } else {
        float other = max(0.0, 1.0 - vMat.x - vMat.y - vMat.z - vMat.w);
        albedo = lin(uSkin) * vMat.x + lin(uHair) * vMat.y + lin(uLips) * vMat.z +
                 lin(uTeeth) * vMat.w + lin(uOther) * other;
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
        specular += lightCol[i] * spec * pow(max(dot(n, h), 0.0), shininess) * step(0.0, ndl);
    }
    vec3 color = (albedo * (ambient + diffuse) + specular) * uOcclusion;
    color = color / (1.0 + 0.12 * color);
    fragColor = vec4(pow(color, vec3(1.0 / 2.2)), 1.0);
}
)";

// A prepared avatar (avatar_asset.h): the glTF base colour (linear factor times the sRGB
// texture), lit by the same key, fill, rim and ambient lights as the built-in head.
const char* const kPreparedVertexShader = R"(#version 300 es
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
uniform mat4 uModelView;
uniform mat4 uProj;
out vec3 vViewPos;
out vec3 vNormal;
out vec2 vUv;
void main() {
    vec4 p = uModelView * vec4(aPos, 1.0);
    vViewPos = p.xyz;
    vNormal = mat3(uModelView) * aNormal;
    vUv = aUv;
    gl_Position = uProj * p;
}
)";

const char* const kPreparedFragmentShader = R"(#version 300 es
precision highp float;
in vec3 vViewPos;
in vec3 vNormal;
in vec2 vUv;
uniform vec4 uColour;         // linear base colour factor
uniform int uHasTexture;
uniform sampler2D uTexture;   // sRGB base colour
out vec4 fragColor;

void main() {
    vec3 n = normalize(vNormal);
    if (!gl_FrontFacing) n = -n;
    vec3 albedo = uColour.rgb;
    if (uHasTexture != 0) albedo *= pow(texture(uTexture, vUv).rgb, vec3(2.2));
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
