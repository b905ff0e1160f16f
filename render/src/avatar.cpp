#include "render/avatar.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "render/gl_util.h"

namespace am::render {

extern const char* const kAvatarVertexShader;
extern const char* const kAvatarFragmentShader;

namespace {

// The viewport cleared to the background, and the depth and culling state the avatar draws
// with; a mirrored projection turns the triangles' winding over.
void beginDraw(const Rgb& background, int x, int y, int w, int h, bool mirrored) {
    glViewport(x, y, w, h);
    glEnable(GL_SCISSOR_TEST);
    glScissor(x, y, w, h);
    glClearColor(background.r, background.g, background.b, 1.f);
    glClearDepthf(1.f);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(mirrored ? GL_CW : GL_CCW);
    glDisable(GL_BLEND);
}

// Back to GL's defaults for what beginDraw set, with nothing bound, for whoever draws next.
void endDraw() {
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glUseProgram(0);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glFrontFace(GL_CCW);
}

// View: the bust stands kViewDistanceMm in front of the virtual camera; the picture shows
// kViewHalfHeightMm above and below the look centre (more if the viewport is narrow).
constexpr float kViewDistanceMm = 650.f;
constexpr float kViewHalfHeightMm = 150.f;
constexpr float kViewHalfWidthMm = 125.f;

float smooth01(float t) {
    t = std::clamp(t, 0.f, 1.f);
    return t * t * (3 - 2 * t);
}

// A material's linear colour under `look`: its base colour times the look's colour over the
// default look's (avatar_asset.h, AvatarLookColour).
Eigen::Vector4f lookColour(const AvatarAssetMaterial& m, const AvatarLook& look) {
    static const AvatarLook kDefault;
    const auto slot = [](const AvatarLook& l, AvatarLookColour c) -> const Rgb& {
        switch (c) {
            case AvatarLookColour::Hair:
                return l.hair;
            case AvatarLookColour::Eyes:
                return l.eye;
            case AvatarLookColour::Lips:
                return l.lips;
            default:
                return l.skin;
        }
    };
    if (m.look == AvatarLookColour::None) return m.baseColor;
    const Rgb& want = slot(look, m.look);
    const Rgb& base = slot(kDefault, m.look);
    const auto ratio = [](float a, float b) { return std::pow(a / std::max(b, 1e-3f), 2.2f); };
    return {m.baseColor[0] * ratio(want.r, base.r), m.baseColor[1] * ratio(want.g, base.g),
            m.baseColor[2] * ratio(want.b, base.b), m.baseColor[3]};
}

// DeformOn::VertexShader's weight texture (avatar_shaders.cpp): a vertex's row of W in
// kWeightTexels RGBA32F texels, kWeightVerticesPerRow vertices to a row (1,280 texels wide,
// within GLES 3.0's least GL_MAX_TEXTURE_SIZE of 2,048; 40 rows for 10,000 vertices).
constexpr int kWeightTexels = (kFeatureCount + 3) / 4;
constexpr int kWeightVerticesPerRow = 256;

// The vertex shader's source for `on`: the version line and the defines it reads.
std::string vertexShaderSource(DeformOn on) {
    std::string s = "#version 300 es\n";
    if (on == DeformOn::VertexShader)
        s += "#define DEFORM_IN_SHADER 1\n#define WEIGHT_TEXELS " + std::to_string(kWeightTexels) +
             "\n#define WEIGHT_VERTICES_PER_ROW " + std::to_string(kWeightVerticesPerRow) + "\n";
    return s + kAvatarVertexShader;
}

// Deterministic 0..1 noise of an integer (blink timing jitter).
float hash01(long k) {
    const double x = std::sin(static_cast<double>(k) * 12.9898 + 78.233) * 43758.5453;
    return static_cast<float>(x - std::floor(x));
}

}  // namespace

// Positions + normals (vertexVbo: dynamic with DeformOn::Cpu, else static, the rest mesh),
// static UVs and indices, one index range and texture per material; the weight texture with
// DeformOn::VertexShader.
struct Avatar::Gl {
    GLuint program = 0;
    GLuint vao = 0, vertexVbo = 0, uvVbo = 0, ibo = 0;
    GLuint weightTexture = 0;
    std::vector<float> vertices;  // position + normal per vertex
    struct Draw {
        GLsizei first = 0, count = 0;
        uint32_t material = 0;
        GLuint texture = 0;  // 0: untextured
    };
    std::vector<Draw> draws;
    std::vector<GLuint> textures;
    struct {
        GLint modelView, proj, colour, hasTexture, texture;
        GLint eyeball, eyeSplitX, lidY, lidShadow, lidShadowMm, lidColour;
        GLint weights, dv;
    } u{};
};

Result<std::unique_ptr<Avatar>> Avatar::loadPrepared(const std::string& path,
                                                     const AvatarLook& look,
                                                     const RetargetParams& retarget,
                                                     const AvatarOptions& options) {
    auto asset = loadAvatarAsset(path);
    if (!asset) return fail("avatar: " + asset.error());
    auto p = std::make_unique<AvatarAsset>(std::move(asset.value()));
    std::unique_ptr<Avatar> a(new Avatar());
    a->look_ = look;
    a->options_ = options;
    a->face_.positions = p->positions;
    a->face_.uvs = p->uvs;
    for (const AvatarAssetDraw& d : p->draws)
        a->face_.indices.insert(a->face_.indices.end(), d.indices.begin(), d.indices.end());
    a->features_ = p->features;
    a->regions_.labels.assign(p->regions.begin(), p->regions.end());
    a->rbf_ = RbfDeformer::fromWeights(p->positions, std::move(p->weights), a->regions_.labels);
    p->weights.resize(0, kFeatureCount);  // moved into rbf_
    a->eyeDistanceMm_ = eyeDistance(a->face_.positions, a->features_);
    a->mouthWidthMm_ = mouthWidth(a->face_.positions, a->features_);
    a->lookCentre_ = p->lookCentre;
    a->pivot_ = p->pivot;
    a->drawIndices_ = a->face_.indices;
    const size_t n = p->positions.size();
    a->deformed_.assign(n, Vec3f::Zero());
    a->normals_.assign(n, Vec3f::Zero());
    a->restComputedNormals_.assign(n, Vec3f::Zero());
    computeNormals(a->face_.positions, a->drawIndices_, a->restComputedNormals_);
    for (size_t e = 0; e < 2; ++e) a->restEyeOpening_[e] = std::max(0.1f, p->eyeOpeningMm[e]);
    a->retargeter_ = Retargeter(retarget, a->eyeDistanceMm_, a->mouthWidthMm_, a->restEyeOpening_);
    a->prepared_ = std::move(p);
    a->findEyeballs();
    return a;
}

bool Avatar::isEyeball(uint32_t material) const {
    return material < eyeball_.size() && eyeball_[material] != 0;
}

void Avatar::findEyeballs() {
    const AvatarAsset& p = *prepared_;
    std::array<Vec3f, 2> centre{Vec3f::Zero(), Vec3f::Zero()};
    for (size_t e = 0; e < 2; ++e) {
        const int first = static_cast<int>(e == 0 ? Feature::REyeOuter : Feature::LEyeOuter);
        for (int k = 0; k < 4; ++k)
            centre[e] += face_.positions[size_t(features_.vertex[first + k])];
        centre[e] /= 4.f;
    }
    eyeSplitX_ = 0.5f * (centre[0].x() + centre[1].x());
    rightEyeFirst_ = centre[0].x() < eyeSplitX_;
    // An eyeball: rigid, and in front view within half the eye distance of an eye's centre
    // (so neither the teeth nor hair that reaches past the eyes).
    const float reach = 0.5f * eyeDistanceMm_;
    const RbfDeformer::Weights& W = rbf_.weights();
    eyeball_.assign(p.materials.size(), 0);
    std::vector<uint8_t> outside(p.materials.size(), 0);
    for (const AvatarAssetDraw& d : p.draws) {
        eyeball_[d.material] = 1;
        for (uint32_t v : d.indices) {
            const Vec3f& x = face_.positions[v];
            const float near =
                std::min((x - centre[0]).head<2>().norm(), (x - centre[1]).head<2>().norm());
            if (near >= reach || !W.row(Eigen::Index(v)).isZero(0.f)) {
                outside[d.material] = 1;
                break;
            }
        }
    }
    for (size_t m = 0; m < eyeball_.size(); ++m) eyeball_[m] &= static_cast<uint8_t>(!outside[m]);

    // The lid's colour: the upper lid's own material at its control vertex (none in a file
    // without materials, which draws nothing).
    if (p.materials.empty()) return;
    for (size_t e = 0; e < 2; ++e) {
        const uint32_t top = static_cast<uint32_t>(
            features_.vertex[static_cast<int>(e == 0 ? Feature::REyeTop : Feature::LEyeTop)]);
        for (const AvatarAssetDraw& d : p.draws)
            if (std::find(d.indices.begin(), d.indices.end(), top) != d.indices.end()) {
                lidMaterial_[e] = d.material;
                break;
            }
        lidTexel_[e] = Vec3f::Ones();
        const int32_t t = p.materials[lidMaterial_[e]].texture;
        if (t < 0) continue;
        const AvatarAssetTexture& tex = p.textures[size_t(t)];
        const Vec2f uv = p.uvs[top];
        const auto wrap = [](float c, uint32_t n) {
            const float f = c - std::floor(c);
            return std::min(n - 1, static_cast<uint32_t>(f * static_cast<float>(n)));
        };
        const size_t i =
            (size_t(wrap(uv.y(), tex.height)) * tex.width + wrap(uv.x(), tex.width)) * 4;
        for (int c = 0; c < 3; ++c)
            lidTexel_[e][c] = std::pow(static_cast<float>(tex.rgba[i + size_t(c)]) / 255.f, 2.2f);
    }
}

Avatar::~Avatar() {
    if (gl_) releaseGl();
}

void Avatar::setRetarget(const RetargetParams& params) {
    retargeter_ = Retargeter(params, eyeDistanceMm_, mouthWidthMm_, restEyeOpening_);
}

void Avatar::deformAvatar(const FeatureDisplacements& dv, std::span<Vec3f> out) const {
    rbf_.deform(dv, out.first(std::min(out.size(), face_.positions.size())));
}

void Avatar::deformVertices(const FeatureDisplacements& dv, std::span<float> vertices) {
    // D = W * dv, then each normal turned by its computed normal's change.
    rbf_.deform(dv, deformed_);
    computeNormals(deformed_, drawIndices_, normals_);
    // Locals, so that the stores to `vertices` do not make the compiler reload the members.
    const Vec3f* file = prepared_->normals.data();
    const Vec3f* computed = normals_.data();
    const Vec3f* restComputed = restComputedNormals_.data();
    const Vec3f* pos = deformed_.data();
    float* out = vertices.data();
    const size_t n = std::min(deformed_.size(), vertices.size() / 6);
    for (size_t v = 0; v < n; ++v, out += 6) {
        Vec3f nrm = file[v] + computed[v] - restComputed[v];
        const float len = nrm.norm();
        nrm = len > 1e-6f ? Vec3f(nrm / len) : file[v];
        out[0] = pos[v].x();
        out[1] = pos[v].y();
        out[2] = pos[v].z();
        out[3] = nrm.x();
        out[4] = nrm.y();
        out[5] = nrm.z();
    }
}

void Avatar::deform(const std::array<Vec3, kFeatureCount>& visitorDv, std::span<Vec3f> out) const {
    FeatureDisplacements dv;
    retargeter_.apply(visitorDv, dv);
    deformAvatar(dv, out);
}

AvatarFrame Avatar::animate(const AvatarInput& in) {
    const AvatarMotion& m = options_.motion;
    const double t = in.timeS;
    const float target = in.visitorPresent ? 1.f : 0.f;
    if (!started_ || m.presenceFadeS <= 0) {
        presence_ = target;
    } else {
        const float dt = static_cast<float>(std::clamp(t - lastTimeS_, 0.0, 1.0));
        const float step = dt / m.presenceFadeS;
        presence_ = target > presence_ ? std::min(target, presence_ + step)
                                       : std::max(target, presence_ - step);
    }
    started_ = true;
    lastTimeS_ = t;
    const float w = smooth01(presence_);

    AvatarFrame f;
    // Idle: breathing (a slow nod and rise), a slow sway, blinks at jittered intervals.
    const double breath =
        m.breathPeriodS > 0 ? std::sin(2 * std::numbers::pi * t / m.breathPeriodS) : 0.0;
    const double sway = std::sin(2 * std::numbers::pi * t / 11.0);
    const double roll = std::sin(2 * std::numbers::pi * t / 7.3 + 1.0);
    const Pose idle = Pose::fromEuler(
        {m.idleSwayDeg * sway,
         1.2 * breath + 0.5 * m.idleSwayDeg * std::sin(2 * std::numbers::pi * t / 17.0),
         0.35 * m.idleSwayDeg * roll},
        Vec3::Zero());
    FeatureDisplacements idleDv = FeatureDisplacements::Zero();
    if (m.blinkIntervalS > 0) {
        const long k = static_cast<long>(std::floor(t / m.blinkIntervalS));
        float closure = 0;
        for (long j : {k - 1, k}) {
            const double start =
                (static_cast<double>(j) + 0.25 + 0.5 * hash01(j)) * m.blinkIntervalS;
            const double s = t - start;
            if (s >= 0 && s < 0.07)
                closure = std::max(closure, smooth01(static_cast<float>(s / 0.07)));
            else if (s >= 0.07 && s < 0.20)
                closure = std::max(closure, 1 - smooth01(static_cast<float>((s - 0.07) / 0.13)));
        }
        const RetargetParams& rp = retargeter_.params();
        for (int e = 0; e < 2; ++e) {
            const int top =
                e == 0 ? static_cast<int>(Feature::REyeTop) : static_cast<int>(Feature::LEyeTop);
            idleDv(top, 1) = closure * std::min(restEyeOpening_[e], rp.limitMm[top]);
        }
    }
    FeatureDisplacements tracked = FeatureDisplacements::Zero();
    if (w > 0) retargeter_.apply(in.dv, tracked);

    const Eigen::Quaterniond qIdle(idle.R);
    const Eigen::Quaterniond qTrack = in.head.R.allFinite()
                                          ? Eigen::Quaterniond(orthonormalize(in.head.R))
                                          : Eigen::Quaterniond::Identity();
    f.R = qIdle.slerp(w, qTrack).toRotationMatrix();
    f.dv = w * tracked + (1 - w) * idleDv;
    f.offsetMm = Vec3f(0, static_cast<float>(-1.5 * breath * (1 - w)), 0);
    return f;
}

AvatarMatrices Avatar::matrices(const AvatarFrame& frame, float aspect) const {
    // Head: p_cv = R (p - pivot) + pivot - look + (0, 0, distance) + offset, in the camera
    // frame of METHOD.md; GL's eye space is (x, -y, -z) of it, and the mirror negates x too.
    AvatarMatrices m;
    m.mirrored = retargeter_.params().mirror;
    const Eigen::Matrix3f R = frame.R.cast<float>();
    const Vec3f shift = -lookCentre_ + Vec3f(0, 0, kViewDistanceMm) + frame.offsetMm;
    Eigen::Matrix4f V = Eigen::Matrix4f::Identity();
    V.diagonal() << (m.mirrored ? -1.f : 1.f), -1.f, -1.f, 1.f;
    Eigen::Matrix4f headM = Eigen::Matrix4f::Identity();
    headM.topLeftCorner<3, 3>() = R;
    headM.topRightCorner<3, 1>() = pivot_ - R * pivot_ + shift;
    m.headModelView = V * headM;
    aspect = aspect > 0 ? aspect : 1.f;
    const float halfH = std::max(kViewHalfHeightMm, kViewHalfWidthMm / aspect);
    const float nearZ = 300.f, farZ = 1200.f;
    const float fy = kViewDistanceMm / halfH;
    m.projection.setZero();
    m.projection(0, 0) = fy / aspect;
    m.projection(1, 1) = fy;
    m.projection(2, 2) = -(farZ + nearZ) / (farZ - nearZ);
    m.projection(2, 3) = -2 * farZ * nearZ / (farZ - nearZ);
    m.projection(3, 2) = -1;
    return m;
}

Status Avatar::initGl(Gl& g) {
    const bool inShader = options_.deformOn == DeformOn::VertexShader;
    const std::string vertexSource = vertexShaderSource(options_.deformOn);
    auto program = buildProgram("avatar", vertexSource.c_str(), kAvatarFragmentShader);
    if (!program) return fail("avatar: " + program.error());
    g.program = *program;
    g.u.modelView = glGetUniformLocation(g.program, "uModelView");
    g.u.proj = glGetUniformLocation(g.program, "uProj");
    g.u.colour = glGetUniformLocation(g.program, "uColour");
    g.u.hasTexture = glGetUniformLocation(g.program, "uHasTexture");
    g.u.texture = glGetUniformLocation(g.program, "uTexture");
    g.u.eyeball = glGetUniformLocation(g.program, "uEyeball");
    g.u.eyeSplitX = glGetUniformLocation(g.program, "uEyeSplitX");
    g.u.lidY = glGetUniformLocation(g.program, "uLidY");
    g.u.lidShadow = glGetUniformLocation(g.program, "uLidShadow");
    g.u.lidShadowMm = glGetUniformLocation(g.program, "uLidShadowMm");
    g.u.lidColour = glGetUniformLocation(g.program, "uLidColour");
    g.u.weights = glGetUniformLocation(g.program, "uWeights");
    g.u.dv = glGetUniformLocation(g.program, "uDv");
    const AvatarAsset& p = *prepared_;

    // Textures are stored decoded: upload and build mipmaps, nothing to decode.
    g.textures.assign(p.textures.size(), 0);
    if (!g.textures.empty())
        glGenTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
    for (size_t t = 0; t < p.textures.size(); ++t) {
        glBindTexture(GL_TEXTURE_2D, g.textures[t]);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, static_cast<GLsizei>(p.textures[t].width),
                     static_cast<GLsizei>(p.textures[t].height), 0, GL_RGBA, GL_UNSIGNED_BYTE,
                     p.textures[t].rgba.data());
        glGenerateMipmap(GL_TEXTURE_2D);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    }
    glBindTexture(GL_TEXTURE_2D, 0);

    const size_t n = deformed_.size();
    if (inShader) {
        // W, row v of it in texels [kWeightTexels * (v % per row), +kWeightTexels) of row
        // v / per row, zero-padded. Float textures filter only with NEAREST (and a texture
        // whose filter wants mipmaps it lacks reads as zero).
        const size_t rows =
            std::max<size_t>(1, (n + kWeightVerticesPerRow - 1) / kWeightVerticesPerRow);
        const size_t width = size_t(kWeightTexels) * kWeightVerticesPerRow;
        GLint maxSize = 0;
        glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
        if (rows > size_t(maxSize) || width > size_t(maxSize))
            return fail("avatar: " + std::to_string(n) + " vertices need a " +
                        std::to_string(width) + " x " + std::to_string(rows) +
                        " weight texture; GL_MAX_TEXTURE_SIZE is " + std::to_string(maxSize));
        std::vector<float> texels(width * rows * 4, 0.f);
        const RbfDeformer::Weights& W = rbf_.weights();
        for (size_t v = 0; v < n; ++v) {
            float* row = &texels[((v / kWeightVerticesPerRow) * width +
                                  (v % kWeightVerticesPerRow) * kWeightTexels) *
                                 4];
            for (int f = 0; f < kFeatureCount; ++f) row[f] = W(Eigen::Index(v), f);
        }
        glGenTextures(1, &g.weightTexture);
        glBindTexture(GL_TEXTURE_2D, g.weightTexture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, static_cast<GLsizei>(width),
                     static_cast<GLsizei>(rows), 0, GL_RGBA, GL_FLOAT, texels.data());
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glBindTexture(GL_TEXTURE_2D, 0);
    }
    GLsizei first = 0;
    for (const AvatarAssetDraw& d : p.draws) {
        const AvatarAssetMaterial& m = p.materials[d.material];
        Gl::Draw draw;
        draw.first = first;
        draw.count = static_cast<GLsizei>(d.indices.size());
        draw.material = d.material;
        draw.texture = m.texture >= 0 ? g.textures[size_t(m.texture)] : 0;
        g.draws.push_back(draw);
        first += draw.count;
    }

    // DeformOn::Cpu fills the vertices every frame; the vertex shader moves the rest mesh.
    g.vertices.assign(n * 6, 0.f);
    if (inShader)
        for (size_t v = 0; v < n; ++v) {
            std::copy_n(face_.positions[v].data(), 3, &g.vertices[6 * v]);
            std::copy_n(prepared_->normals[v].data(), 3, &g.vertices[6 * v + 3]);
        }
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vertexVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vertexVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(g.vertices.size() * sizeof(float)),
                 inShader ? g.vertices.data() : nullptr,
                 inShader ? GL_STATIC_DRAW : GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    static_assert(sizeof(Vec2f) == 2 * sizeof(float), "Vec2f must be tightly packed");
    glGenBuffers(1, &g.uvVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.uvVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.uvs.size() * sizeof(Vec2f)),
                 p.uvs.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(Vec2f), nullptr);
    glGenBuffers(1, &g.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(drawIndices_.size() * sizeof(uint32_t)),
                 drawIndices_.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    return {};
}

Status Avatar::initGl() {
    if (gl_) return {};
    glGetError();  // drop errors of whoever used the context before
    auto g = std::make_unique<Gl>();
    const Status s = initGl(*g);
    gl_ = std::move(g);
    const std::string err = s ? glErrors("avatar: GL setup") : s.error();
    if (!err.empty()) {
        releaseGl();
        return fail(err);
    }
    return {};
}

void Avatar::releaseGl() {
    if (!gl_) return;
    Gl& g = *gl_;
    const GLuint buffers[] = {g.vertexVbo, g.uvVbo, g.ibo};
    glDeleteBuffers(3, buffers);
    if (g.weightTexture) glDeleteTextures(1, &g.weightTexture);
    if (!g.textures.empty())
        glDeleteTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
    glDeleteVertexArrays(1, &g.vao);
    if (g.program) glDeleteProgram(g.program);
    gl_.reset();
}

void Avatar::setLidUniforms(const Gl& g, const FeatureDisplacements& dv) const {
    // The lid line comes down with the eye's closure, the share of a shut eye the visitor's
    // lids show (Retargeter::eyeClosure), not with the mesh's lid, which a large eye's RBF
    // moves only part of its opening: open, it stands a quarter of the rest opening above the
    // upper lid (higher with a raised lid), where the mesh hides the eyeball, so an open eye
    // looks as the model does; shut, it meets the lower lid (at rest, or lowered), and the
    // shadow under it darkens with the closure.
    std::array<float, 2> lidY{}, shadow{}, shadowMm{};
    std::array<float, 6> colour{};
    for (size_t e = 0; e < 2; ++e) {
        const int top = static_cast<int>(e == 0 ? Feature::REyeTop : Feature::LEyeTop);
        const float topY = face_.positions[size_t(features_.vertex[top])].y();
        const float bottomY = face_.positions[size_t(features_.vertex[top + 1])].y();
        const float rest = restEyeOpening_[e];
        const float closure = retargeter_.eyeClosure(dv, static_cast<int>(e));
        const float openY = topY + std::min(0.f, dv(top, 1)) - 0.25f * rest;
        const float shutY = bottomY + std::max(0.f, dv(top + 1, 1));
        const Eigen::Vector4f c = prepared_->materials.empty()
                                      ? Eigen::Vector4f::Ones()
                                      : lookColour(prepared_->materials[lidMaterial_[e]], look_);
        const size_t s = (e == 0) == rightEyeFirst_ ? 0 : 1;  // the shader's eye (by x)
        lidY[s] = openY + closure * (shutY - openY);
        shadow[s] = closure;
        shadowMm[s] = std::max(0.5f, 0.15f * rest);
        for (int k = 0; k < 3; ++k) colour[3 * s + size_t(k)] = c[k] * lidTexel_[e][k];
    }
    glUniform1f(g.u.eyeSplitX, eyeSplitX_);
    glUniform1fv(g.u.lidY, 2, lidY.data());
    glUniform1fv(g.u.lidShadow, 2, shadow.data());
    glUniform1fv(g.u.lidShadowMm, 2, shadowMm.data());
    glUniform3fv(g.u.lidColour, 2, colour.data());
}

void Avatar::draw(const AvatarInput& input, int viewportX, int viewportY, int w, int h) {
    if (!gl_ || w <= 0 || h <= 0) return;
    Gl& g = *gl_;
    const AvatarFrame frame = animate(input);

    const bool inShader = g.weightTexture != 0;
    if (!inShader) deformVertices(frame.dv, g.vertices);
    const AvatarMatrices mats = matrices(frame, static_cast<float>(w) / static_cast<float>(h));

    beginDraw(look_.background, viewportX, viewportY, w, h, mats.mirrored);

    glUseProgram(g.program);
    glUniformMatrix4fv(g.u.proj, 1, GL_FALSE, mats.projection.data());
    glUniformMatrix4fv(g.u.modelView, 1, GL_FALSE, mats.headModelView.data());
    glUniform1i(g.u.texture, 0);
    glActiveTexture(GL_TEXTURE0);
    setLidUniforms(g, frame.dv);
    glBindVertexArray(g.vao);
    if (inShader) {
        std::array<float, 3 * kFeatureCount> dv{};  // row-major: one vec3 per feature
        for (int f = 0; f < kFeatureCount; ++f)
            for (int c = 0; c < 3; ++c) dv[size_t(3 * f + c)] = frame.dv(f, c);
        glUniform3fv(g.u.dv, kFeatureCount, dv.data());
        glUniform1i(g.u.weights, 1);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, g.weightTexture);
        glActiveTexture(GL_TEXTURE0);
    } else {
        glBindBuffer(GL_ARRAY_BUFFER, g.vertexVbo);
        glBufferSubData(GL_ARRAY_BUFFER, 0,
                        static_cast<GLsizeiptr>(g.vertices.size() * sizeof(float)),
                        g.vertices.data());
    }
    // One draw call per material.
    for (const Gl::Draw& d : g.draws) {
        const Eigen::Vector4f c = lookColour(prepared_->materials[d.material], look_);
        glUniform4f(g.u.colour, c[0], c[1], c[2], c[3]);
        glUniform1i(g.u.hasTexture, d.texture != 0 ? 1 : 0);
        glUniform1i(g.u.eyeball, isEyeball(d.material) ? 1 : 0);
        glBindTexture(GL_TEXTURE_2D, d.texture);
        glDrawElements(
            GL_TRIANGLES, d.count, GL_UNSIGNED_INT,
            reinterpret_cast<const void*>(static_cast<size_t>(d.first) * sizeof(uint32_t)));
    }

    glBindTexture(GL_TEXTURE_2D, 0);
    if (inShader) {
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, 0);
        glActiveTexture(GL_TEXTURE0);
    }
    endDraw();
}

}  // namespace am::render
