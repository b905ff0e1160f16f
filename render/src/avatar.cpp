#include "render/avatar.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "render/gl_util.h"

namespace am::render {

extern const char* const kAvatarVertexShader;
extern const char* const kAvatarFragmentShader;
extern const char* const kPreparedVertexShader;
extern const char* const kPreparedFragmentShader;

namespace {

// The viewport cleared to the background, and the depth and culling state both heads draw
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

// Deterministic 0..1 noise of an integer (blink timing jitter).
float hash01(long k) {
    const double x = std::sin(static_cast<double>(k) * 12.9898 + 78.233) * 43758.5453;
    return static_cast<float>(x - std::floor(x));
}

}  // namespace

struct Avatar::Gl {
    GLuint program = 0;
    GLuint faceVao = 0, faceDynamicVbo = 0, faceMaterialVbo = 0, faceIbo = 0;
    GLsizei faceIndexCount = 0;
    GLuint partsVao = 0, partsVbo = 0, partsIbo = 0;
    struct Range {
        GLsizei first = 0, count = 0;
    };
    Range ears, hair, neck, eyes, mouth;
    std::vector<float> faceDynamic;  // position + normal per face and shell vertex
    struct {
        GLint modelView, proj, mode, skin, hair, lips, teeth, other, iris, spec, occlusion,
            eyeCentre, eyeRadii, lidY, hairPlane;
    } u{};

    // A prepared avatar: dynamic positions + normals (faceDynamicVbo), static UVs and
    // indices, one index range and texture per material.
    GLuint preparedUvVbo = 0;
    struct Draw {
        Range range;
        Eigen::Vector4f colour;
        GLuint texture = 0;  // 0: untextured
    };
    std::vector<Draw> draws;
    std::vector<GLuint> textures;
    struct {
        GLint modelView, proj, colour, hasTexture, texture;
    } pu{};
};

Result<std::unique_ptr<Avatar>> Avatar::load(const std::string& assetsDir, const AvatarLook& look,
                                             const RetargetParams& retarget,
                                             const AvatarOptions& options) {
    auto mesh = loadObjMesh(assetsDir + "/canonical_face_model.obj");
    if (!mesh) return fail("avatar: " + mesh.error());
    if (mesh->vertexCount() != 468)
        return fail("avatar: " + assetsDir +
                    "/canonical_face_model.obj: expected the 468-vertex "
                    "MediaPipe canonical face model, got " +
                    std::to_string(mesh->vertexCount()) + " vertices");
    auto features = loadFeatureMap(assetsDir + "/features.csv", mesh->vertexCount());
    if (!features) return fail("avatar: " + features.error());

    std::unique_ptr<Avatar> a(new Avatar());
    a->look_ = look;
    a->options_ = options;
    a->face_ = std::move(mesh.value());
    a->features_ = features.value();
    openEyesAndMouth(a->face_);

    a->regions_ = avatarRegions(a->face_.positions, a->features_, options.regionControlWeight);
    auto rbf = RbfDeformer::build(a->face_.positions, a->face_.indices, a->features_, a->regions_,
                                  options.rbf);
    if (!rbf) return fail("avatar: " + rbf.error());
    a->rbf_ = std::move(rbf.value());
    a->eyeDistanceMm_ = eyeDistance(a->face_.positions, a->features_);
    a->mouthWidthMm_ = mouthWidth(a->face_.positions, a->features_);
    a->parts_ = buildHeadParts(a->face_, a->features_);

    const size_t n = a->face_.positions.size() + a->parts_.shellParent.size();
    a->drawIndices_ = a->face_.indices;
    a->drawIndices_.insert(a->drawIndices_.end(), a->parts_.shellIndices.begin(),
                           a->parts_.shellIndices.end());
    a->deformed_.assign(n, Vec3f::Zero());
    a->normals_.assign(n, Vec3f::Zero());
    a->faceMaterial_.assign(n, Vec4f(1, 0, 0, 0));
    for (int v : kOuterLipLoop) a->faceMaterial_[v] = Vec4f(0, 0, 1, 0);
    for (int v : kInnerLipLoop) a->faceMaterial_[v] = Vec4f(0, 0, 1, 0);
    for (int v : kRightBrow) a->faceMaterial_[v] = Vec4f(0.4f, 0.6f, 0, 0);
    for (int v : kLeftBrow) a->faceMaterial_[v] = Vec4f(0.4f, 0.6f, 0, 0);
    for (int e = 0; e < 2; ++e) {
        const auto [top, bottom] = a->lidVertices(e);
        a->restEyeOpening_[e] =
            std::max(0.1f, a->face_.positions[bottom].y() - a->face_.positions[top].y());
    }
    a->retargeter_ = Retargeter(retarget, a->eyeDistanceMm_, a->mouthWidthMm_, a->restEyeOpening_);
    return a;
}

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
    // Framing: the view centres on the middle of the model's box; the head turns about the
    // middle of its lowest edge (the top of a neck, if it has one).
    Vec3f lo = p->positions[0], hi = lo;
    for (const Vec3f& v : p->positions) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    const Vec3f mid = 0.5f * (lo + hi);
    a->parts_.lookCentre = mid;
    a->parts_.pivot = Vec3f(mid.x(), hi.y(), mid.z());
    a->drawIndices_ = a->face_.indices;
    const size_t n = p->positions.size();
    a->deformed_.assign(n, Vec3f::Zero());
    a->normals_.assign(n, Vec3f::Zero());
    a->restComputedNormals_.assign(n, Vec3f::Zero());
    computeNormals(a->face_.positions, a->drawIndices_, a->restComputedNormals_);
    for (size_t e = 0; e < 2; ++e) a->restEyeOpening_[e] = std::max(0.1f, p->eyeOpeningMm[e]);
    a->retargeter_ = Retargeter(retarget, a->eyeDistanceMm_, a->mouthWidthMm_, a->restEyeOpening_);
    a->prepared_ = std::move(p);
    return a;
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

void Avatar::deform(const std::array<Vec3, kFeatureCount>& visitorDv, std::span<Vec3f> out) const {
    FeatureDisplacements dv;
    retargeter_.apply(visitorDv, dv);
    deformAvatar(dv, out);
}

std::pair<int, int> Avatar::lidVertices(int eye) const {
    const Feature top = eye == 0 ? Feature::REyeTop : Feature::LEyeTop;
    const Feature bottom = eye == 0 ? Feature::REyeBottom : Feature::LEyeBottom;
    return {features_.vertex[static_cast<int>(top)], features_.vertex[static_cast<int>(bottom)]};
}

float Avatar::eyeOpenness(std::span<const Vec3f> deformed, int eye) const {
    const auto [top, bottom] = lidVertices(eye);
    return std::clamp((deformed[bottom].y() - deformed[top].y()) / restEyeOpening_[eye], 0.f, 1.5f);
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
    const Vec3f shift = -parts_.lookCentre + Vec3f(0, 0, kViewDistanceMm) + frame.offsetMm;
    Eigen::Matrix4f V = Eigen::Matrix4f::Identity();
    V.diagonal() << (m.mirrored ? -1.f : 1.f), -1.f, -1.f, 1.f;
    Eigen::Matrix4f headM = Eigen::Matrix4f::Identity();
    headM.topLeftCorner<3, 3>() = R;
    headM.topRightCorner<3, 1>() = parts_.pivot - R * parts_.pivot + shift;
    Eigen::Matrix4f neckM = Eigen::Matrix4f::Identity();
    neckM.topRightCorner<3, 1>() = shift;
    m.headModelView = V * headM;
    m.neckModelView = V * neckM;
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

Status Avatar::initPreparedGl(Gl& g) {
    auto program = buildProgram("prepared avatar", kPreparedVertexShader, kPreparedFragmentShader);
    if (!program) return fail("avatar: " + program.error());
    g.program = *program;
    g.pu.modelView = glGetUniformLocation(g.program, "uModelView");
    g.pu.proj = glGetUniformLocation(g.program, "uProj");
    g.pu.colour = glGetUniformLocation(g.program, "uColour");
    g.pu.hasTexture = glGetUniformLocation(g.program, "uHasTexture");
    g.pu.texture = glGetUniformLocation(g.program, "uTexture");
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
    GLsizei first = 0;
    for (const AvatarAssetDraw& d : p.draws) {
        const AvatarAssetMaterial& m = p.materials[d.material];
        Gl::Draw draw;
        draw.range = {first, static_cast<GLsizei>(d.indices.size())};
        draw.colour = m.baseColor;
        draw.texture = m.texture >= 0 ? g.textures[size_t(m.texture)] : 0;
        g.draws.push_back(draw);
        first += draw.range.count;
    }

    g.faceDynamic.assign(deformed_.size() * 6, 0.f);
    g.faceIndexCount = static_cast<GLsizei>(drawIndices_.size());
    glGenVertexArrays(1, &g.faceVao);
    glBindVertexArray(g.faceVao);
    glGenBuffers(1, &g.faceDynamicVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.faceDynamicVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(g.faceDynamic.size() * sizeof(float)),
                 nullptr, GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    static_assert(sizeof(Vec2f) == 2 * sizeof(float), "Vec2f must be tightly packed");
    glGenBuffers(1, &g.preparedUvVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.preparedUvVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.uvs.size() * sizeof(Vec2f)),
                 p.uvs.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(Vec2f), nullptr);
    glGenBuffers(1, &g.faceIbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.faceIbo);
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
    if (prepared_) {
        auto g = std::make_unique<Gl>();
        const Status s = initPreparedGl(*g);
        gl_ = std::move(g);
        const std::string err = s ? glErrors("avatar: GL setup") : s.error();
        if (!err.empty()) {
            releaseGl();
            return fail(err);
        }
        return {};
    }
    auto program = buildProgram("avatar", kAvatarVertexShader, kAvatarFragmentShader);
    if (!program) return fail("avatar: " + program.error());
    auto g = std::make_unique<Gl>();
    g->program = *program;
    const GLuint p = g->program;
    g->u.modelView = glGetUniformLocation(p, "uModelView");
    g->u.proj = glGetUniformLocation(p, "uProj");
    g->u.mode = glGetUniformLocation(p, "uMode");
    g->u.skin = glGetUniformLocation(p, "uSkin");
    g->u.hair = glGetUniformLocation(p, "uHair");
    g->u.lips = glGetUniformLocation(p, "uLips");
    g->u.teeth = glGetUniformLocation(p, "uTeeth");
    g->u.other = glGetUniformLocation(p, "uOther");
    g->u.iris = glGetUniformLocation(p, "uIris");
    g->u.spec = glGetUniformLocation(p, "uSpec");
    g->u.occlusion = glGetUniformLocation(p, "uOcclusion");
    g->u.eyeCentre = glGetUniformLocation(p, "uEyeCentre");
    g->u.eyeRadii = glGetUniformLocation(p, "uEyeRadii");
    g->u.lidY = glGetUniformLocation(p, "uLidY");
    g->u.hairPlane = glGetUniformLocation(p, "uHairPlane");

    // Face: dynamic positions + normals, static materials and indices (face then skirt).
    const size_t n = deformed_.size();
    g->faceDynamic.assign(n * 6, 0.f);
    const std::vector<uint32_t>& faceIndices = drawIndices_;
    g->faceIndexCount = static_cast<GLsizei>(faceIndices.size());
    glGenVertexArrays(1, &g->faceVao);
    glBindVertexArray(g->faceVao);
    glGenBuffers(1, &g->faceDynamicVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g->faceDynamicVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(g->faceDynamic.size() * sizeof(float)),
                 nullptr, GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
    glGenBuffers(1, &g->faceMaterialVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g->faceMaterialVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(faceMaterial_.size() * sizeof(Vec4f)),
                 faceMaterial_.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(Vec4f), nullptr);
    glGenBuffers(1, &g->faceIbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g->faceIbo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(faceIndices.size() * sizeof(uint32_t)), faceIndices.data(),
                 GL_STATIC_DRAW);

    // Rigid parts in one buffer.
    std::vector<PartVertex> vertices;
    std::vector<uint32_t> indices;
    auto append = [&](const Part& part, Gl::Range& range) {
        const uint32_t base = static_cast<uint32_t>(vertices.size());
        range.first = static_cast<GLsizei>(indices.size());
        range.count = static_cast<GLsizei>(part.indices.size());
        vertices.insert(vertices.end(), part.vertices.begin(), part.vertices.end());
        for (uint32_t i : part.indices) indices.push_back(base + i);
    };
    append(parts_.ears, g->ears);
    append(parts_.hair, g->hair);
    append(parts_.neck, g->neck);
    append(parts_.eyes, g->eyes);
    append(parts_.mouth, g->mouth);
    static_assert(sizeof(PartVertex) == 10 * sizeof(float), "PartVertex must be tightly packed");
    glGenVertexArrays(1, &g->partsVao);
    glBindVertexArray(g->partsVao);
    glGenBuffers(1, &g->partsVbo);
    glBindBuffer(GL_ARRAY_BUFFER, g->partsVbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(PartVertex)),
                 vertices.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(PartVertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(PartVertex),
                          reinterpret_cast<const void*>(offsetof(PartVertex, normal)));
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, sizeof(PartVertex),
                          reinterpret_cast<const void*>(offsetof(PartVertex, material)));
    glGenBuffers(1, &g->partsIbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g->partsIbo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)), indices.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);

    gl_ = std::move(g);
    if (const std::string err = glErrors("avatar: GL setup"); !err.empty()) {
        releaseGl();
        return fail(err);
    }
    return {};
}

void Avatar::releaseGl() {
    if (!gl_) return;
    Gl& g = *gl_;
    const GLuint buffers[] = {g.faceDynamicVbo, g.faceMaterialVbo, g.faceIbo,
                              g.partsVbo,       g.partsIbo,        g.preparedUvVbo};
    glDeleteBuffers(6, buffers);
    if (!g.textures.empty())
        glDeleteTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
    const GLuint vaos[] = {g.faceVao, g.partsVao};
    glDeleteVertexArrays(2, vaos);
    if (g.program) glDeleteProgram(g.program);
    gl_.reset();
}

void Avatar::draw(const AvatarInput& input, int viewportX, int viewportY, int w, int h) {
    if (!gl_ || w <= 0 || h <= 0) return;
    Gl& g = *gl_;

    // CPU: animate, deform, normals, skirt.
    const AvatarFrame frame = animate(input);
    if (prepared_) {
        drawPrepared(frame, viewportX, viewportY, w, h);
        return;
    }
    const size_t nFace = face_.positions.size();
    rbf_.deform(frame.dv, std::span<Vec3f>(deformed_).first(nFace));
    for (size_t k = 0; k < parts_.shellParent.size(); ++k) {
        const int parent = parts_.shellParent[k];
        deformed_[nFace + k] =
            parts_.shellRest[k] +
            parts_.shellFollow[k] * (deformed_[parent] - face_.positions[parent]);
    }
    computeNormals(deformed_, drawIndices_, normals_);
    for (size_t v = 0; v < deformed_.size(); ++v) {
        std::copy_n(deformed_[v].data(), 3, &g.faceDynamic[6 * v]);
        std::copy_n(normals_[v].data(), 3, &g.faceDynamic[6 * v + 3]);
    }
    std::array<float, 2> lid{};
    for (int e = 0; e < 2; ++e) {
        const float open = smooth01((eyeOpenness(deformed_, e) - 0.15f) / 0.8f);
        lid[e] = parts_.lidClosedY[e] + (parts_.lidOpenY[e] - parts_.lidClosedY[e]) * open;
    }

    const AvatarMatrices mats = matrices(frame, static_cast<float>(w) / static_cast<float>(h));
    const bool mirrored = mats.mirrored;

    // GL.
    beginDraw(look_.background, viewportX, viewportY, w, h, mirrored);

    glUseProgram(g.program);
    auto rgb = [](GLint loc, const Rgb& c) { glUniform3f(loc, c.r, c.g, c.b); };
    rgb(g.u.skin, look_.skin);
    rgb(g.u.hair, look_.hair);
    rgb(g.u.lips, look_.lips);
    rgb(g.u.iris, look_.eye);
    glUniform3f(g.u.teeth, 0.86f, 0.84f, 0.78f);
    glUniform3f(g.u.other, 0.35f, 0.08f, 0.08f);
    glUniformMatrix4fv(g.u.proj, 1, GL_FALSE, mats.projection.data());
    const float centres[6] = {parts_.eyeCentre[0].x(), parts_.eyeCentre[0].y(),
                              parts_.eyeCentre[0].z(), parts_.eyeCentre[1].x(),
                              parts_.eyeCentre[1].y(), parts_.eyeCentre[1].z()};
    glUniform3fv(g.u.eyeCentre, 2, centres);
    glUniform3f(g.u.eyeRadii, parts_.eyeRadii.x(), parts_.eyeRadii.y(), parts_.eyeRadii.z());
    glUniform1fv(g.u.lidY, 2, lid.data());
    glUniform4f(g.u.hairPlane, parts_.hairPlane.x(), parts_.hairPlane.y(), parts_.hairPlane.z(),
                parts_.hairPlane.w());

    auto surface = [&](int mode, float spec, float shininess, float occlusion) {
        glUniform1i(g.u.mode, mode);
        glUniform2f(g.u.spec, spec, shininess);
        glUniform1f(g.u.occlusion, occlusion);
    };
    auto drawRange = [](const Gl::Range& r) {
        glDrawElements(
            GL_TRIANGLES, r.count, GL_UNSIGNED_INT,
            reinterpret_cast<const void*>(static_cast<size_t>(r.first) * sizeof(uint32_t)));
    };

    // Neck (not turned with the head).
    glBindVertexArray(g.partsVao);
    glUniformMatrix4fv(g.u.modelView, 1, GL_FALSE, mats.neckModelView.data());
    surface(0, 0.08f, 16.f, 0.92f);
    drawRange(g.neck);
    // Rigid head parts.
    glUniformMatrix4fv(g.u.modelView, 1, GL_FALSE, mats.headModelView.data());
    surface(0, 0.10f, 16.f, 1.f);
    drawRange(g.ears);
    surface(1, 0.7f, 80.f, 1.f);
    drawRange(g.eyes);
    surface(0, 0.15f, 30.f, 0.55f);
    drawRange(g.mouth);
    surface(2, 0.22f, 10.f, 1.f);
    drawRange(g.hair);
    // Face.
    glBindVertexArray(g.faceVao);
    glBindBuffer(GL_ARRAY_BUFFER, g.faceDynamicVbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0,
                    static_cast<GLsizeiptr>(g.faceDynamic.size() * sizeof(float)),
                    g.faceDynamic.data());
    surface(0, 0.12f, 18.f, 1.f);
    glDrawElements(GL_TRIANGLES, g.faceIndexCount, GL_UNSIGNED_INT, nullptr);

    endDraw();
}

void Avatar::drawPrepared(const AvatarFrame& frame, int viewportX, int viewportY, int w, int h) {
    Gl& g = *gl_;
    // CPU: D = W * dv, then each normal turned by its computed normal's change.
    rbf_.deform(frame.dv, deformed_);
    computeNormals(deformed_, drawIndices_, normals_);
    const std::vector<Vec3f>& fileNormals = prepared_->normals;
    for (size_t v = 0; v < deformed_.size(); ++v) {
        Vec3f nrm = fileNormals[v] + normals_[v] - restComputedNormals_[v];
        const float len = nrm.norm();
        nrm = len > 1e-6f ? Vec3f(nrm / len) : fileNormals[v];
        std::copy_n(deformed_[v].data(), 3, &g.faceDynamic[6 * v]);
        std::copy_n(nrm.data(), 3, &g.faceDynamic[6 * v + 3]);
    }
    const AvatarMatrices mats = matrices(frame, static_cast<float>(w) / static_cast<float>(h));

    beginDraw(look_.background, viewportX, viewportY, w, h, mats.mirrored);

    glUseProgram(g.program);
    glUniformMatrix4fv(g.pu.proj, 1, GL_FALSE, mats.projection.data());
    glUniformMatrix4fv(g.pu.modelView, 1, GL_FALSE, mats.headModelView.data());
    glUniform1i(g.pu.texture, 0);
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(g.faceVao);
    glBindBuffer(GL_ARRAY_BUFFER, g.faceDynamicVbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0,
                    static_cast<GLsizeiptr>(g.faceDynamic.size() * sizeof(float)),
                    g.faceDynamic.data());
    // One draw call per material.
    for (const Gl::Draw& d : g.draws) {
        glUniform4f(g.pu.colour, d.colour[0], d.colour[1], d.colour[2], d.colour[3]);
        glUniform1i(g.pu.hasTexture, d.texture != 0 ? 1 : 0);
        glBindTexture(GL_TEXTURE_2D, d.texture);
        glDrawElements(
            GL_TRIANGLES, d.range.count, GL_UNSIGNED_INT,
            reinterpret_cast<const void*>(static_cast<size_t>(d.range.first) * sizeof(uint32_t)));
    }

    glBindTexture(GL_TEXTURE_2D, 0);
    endDraw();
}

}  // namespace am::render
