#include "synthetic/synthetic_head.h"

#include <GLES3/gl3.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "render/gl_util.h"
#include "render/kmeans.h"

namespace am::hal {

// The head is made of render's pieces: its mesh and face map, the avatar's head parts and
// regions, the RBF, and the GL helpers.
using render::avatarRegions;
using render::buildHeadParts;
using render::buildProgram;
using render::computeNormals;
using render::FeatureDisplacements;
using render::glErrors;
using render::HeadParts;
using render::kInnerLipLoop;
using render::KMeansResult;
using render::loadFeatureMap;
using render::loadObjMesh;
using render::Mesh;
using render::openEyesAndMouth;
using render::Part;
using render::PartVertex;
using render::RbfDeformer;
using render::RbfParams;
using render::removeTrianglesInside;
using render::Vec2f;
using render::Vec3f;

namespace {

using Vec2 = Eigen::Vector2d;

Result<std::array<int, 68>> loadIbugMap(const std::string& path, int vertexCount) {
    std::ifstream in(path);
    if (!in) return fail(path + ": cannot open");
    std::array<int, 68> map;
    map.fill(-1);
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (line.empty() || line[0] == '#' || line.rfind("ibug68", 0) == 0) continue;
        int i = -1, v = -1;
        if (std::sscanf(line.c_str(), "%d,%d", &i, &v) != 2 || i < 0 || i >= 68 || v < 0 ||
            v >= vertexCount)
            return fail(path + ":" + std::to_string(lineNo) + ": expected 'ibug68,vertex'");
        map[static_cast<size_t>(i)] = v;
    }
    for (int i = 0; i < 68; ++i)
        if (map[static_cast<size_t>(i)] < 0)
            return fail(path + ": iBUG point " + std::to_string(i) + " is missing");
    return map;
}

// Mean photo colour (linear 0..1) over small windows around the given photo points.
std::array<float, 3> meanColour(const RgbImage& photo, std::span<const Vec2> points) {
    double sum[3] = {0, 0, 0};
    long n = 0;
    for (const Vec2& p : points)
        for (int dy = -2; dy <= 2; ++dy)
            for (int dx = -2; dx <= 2; ++dx) {
                const int x = static_cast<int>(std::lround(p.x())) + dx;
                const int y = static_cast<int>(std::lround(p.y())) + dy;
                if (x < 0 || y < 0 || x >= photo.width || y >= photo.height) continue;
                for (int c = 0; c < 3; ++c) sum[c] += photo.row(y)[3 * x + c];
                ++n;
            }
    if (n == 0) return {0.8f, 0.62f, 0.5f};
    return {static_cast<float>(sum[0] / n / 255), static_cast<float>(sum[1] / n / 255),
            static_cast<float>(sum[2] / n / 255)};
}

}  // namespace

Result<Landmarks68> loadPts(const std::string& path) {
    std::ifstream in(path);
    if (!in) return fail(path + ": cannot open");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t open = text.find('{');
    if (open == std::string::npos) return fail(path + ": not a .pts file (no '{')");
    std::istringstream body(text.substr(open + 1));
    Landmarks68 pts;
    for (int i = 0; i < 68; ++i) {
        double x = 0, y = 0;
        if (!(body >> x >> y)) return fail(path + ": expected 68 points, got " + std::to_string(i));
        pts[static_cast<size_t>(i)] = {x, y};
    }
    return pts;
}

Result<SyntheticHead> SyntheticHead::build(const std::string& assetsDir, const RgbImage& photo,
                                           const Landmarks68& landmarks) {
    if (photo.width <= 0 || photo.height <= 0) return fail("synthetic head: empty photo");
    auto mesh = loadObjMesh(assetsDir + "/canonical_face_model.obj");
    if (!mesh) return fail("synthetic head: " + mesh.error());
    if (mesh->vertexCount() != 468)
        return fail("synthetic head: expected the 468-vertex MediaPipe canonical face model");
    auto controls = loadFeatureMap(assetsDir + "/features.csv", mesh->vertexCount());
    if (!controls) return fail("synthetic head: " + controls.error());
    auto ibug = loadIbugMap(assetsDir + "/ibug68_to_mediapipe.csv", mesh->vertexCount());
    if (!ibug) return fail("synthetic head: " + ibug.error());

    SyntheticHead h;
    h.controls_ = *controls;
    h.ibug_ = *ibug;
    // The lips shut at rest and the mouth slit opened (so mouth_open shows the inside), but
    // the eyes kept closed over by the mesh: the photo's eyes are its texture.
    // The RBF measures its distances over the opened mesh (as the avatar's), so that lids and
    // lips move apart.
    std::vector<uint32_t> openedIndices;
    {
        Mesh opened = *mesh;
        openEyesAndMouth(opened);
        mesh->positions = opened.positions;
        openedIndices = std::move(opened.indices);
        removeTrianglesInside(*mesh, kInnerLipLoop);
    }
    h.face_ = std::move(*mesh);
    std::vector<Vec3f>& P = h.face_.positions;
    const std::vector<Vec3f> canonical = P;

    auto ibugPoint = [&](int i) -> Vec3f { return P[static_cast<size_t>(h.ibug_[i])]; };
    auto eyeCentre = [&](int first) {  // iBUG eye points first..first+5
        Vec3f c = Vec3f::Zero();
        for (int k = 0; k < 6; ++k) c += ibugPoint(first + k);
        return Vec3f(c / 6.f);
    };
    // Real size: 63 mm between the eye centres.
    const float scale = kInterPupilMm / (eyeCentre(42) - eyeCentre(36)).norm();
    for (Vec3f& p : P) p *= scale;

    // Weak-perspective fit x = A X + b (least squares), then the nearest scaled rotation.
    Eigen::Matrix<double, 68, 4> D;
    Eigen::Matrix<double, 68, 2> Y;
    for (int i = 0; i < 68; ++i) {
        D.row(i) << ibugPoint(i).cast<double>().transpose(), 1.0;
        Y.row(i) = landmarks[static_cast<size_t>(i)].transpose();
    }
    const Eigen::Matrix<double, 4, 2> sol = D.colPivHouseholderQr().solve(Y);
    const Eigen::Matrix<double, 2, 3> A = sol.topRows(3).transpose();
    Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double s = 0.5 * (svd.singularValues()(0) + svd.singularValues()(1));
    const Eigen::Matrix<double, 2, 3> R2 =
        svd.matrixU() * Eigen::Matrix<double, 2, 3>::Identity() * svd.matrixV().transpose();
    Mat3 R3;
    R3.row(0) = R2.row(0);
    R3.row(1) = R2.row(1);
    R3.row(2) = R2.row(0).cross(R2.row(1));
    Vec2 meanX = Vec2::Zero();
    Vec3 meanP = Vec3::Zero();
    for (int i = 0; i < 68; ++i) {
        meanX += landmarks[static_cast<size_t>(i)];
        meanP += ibugPoint(i).cast<double>();
    }
    const Vec2 b = meanX / 68 - s * R2 * (meanP / 68);
    auto projectPhoto = [&](const Vec3f& p) -> Vec2 { return s * R2 * p.cast<double>() + b; };

    // A photo of a turned head shows one cheek edge-on: its jaw points are the silhouette,
    // not the mesh's jaw vertices, and the texture there is background. Those points are left
    // out of the correction and that half takes its mirror twin's texture.
    const double photoYawDeg = std::asin(std::clamp(-R3(2, 0), -1.0, 1.0)) * 180 / M_PI;
    const int hiddenSide = photoYawDeg > 8 ? -1 : photoYawDeg < -8 ? 1 : 0;  // sign of x hidden
    std::vector<int> used;
    for (int i = 0; i < 68; ++i) {
        const bool farJaw = (hiddenSide < 0 && i <= 6) || (hiddenSide > 0 && i >= 10 && i <= 16);
        if (!farJaw) used.push_back(i);
    }
    h.fitPoints_ = static_cast<int>(used.size());

    // In-plane correction: a Gaussian RBF (in the photo plane, mm) through the residuals, so
    // that it fades to nothing away from the landmarks. Several iBUG points can share a
    // vertex: the ridge averages them.
    {
        constexpr double kSigmaMm = 20, kRidge = 0.02;
        const auto m = static_cast<Eigen::Index>(used.size());
        Eigen::MatrixXd q(m, 2), r(m, 2);
        for (Eigen::Index k = 0; k < m; ++k) {
            const int i = used[static_cast<size_t>(k)];
            q.row(k) = (R2 * ibugPoint(i).cast<double>()).transpose();
            r.row(k) =
                ((landmarks[static_cast<size_t>(i)] - projectPhoto(ibugPoint(i))) / s).transpose();
        }
        Eigen::MatrixXd K(m, m);
        for (Eigen::Index i = 0; i < m; ++i)
            for (Eigen::Index j = 0; j < m; ++j)
                K(i, j) = std::exp(-(q.row(i) - q.row(j)).squaredNorm() / (kSigmaMm * kSigmaMm));
        K.diagonal().array() += kRidge;
        const Eigen::MatrixXd c = K.ldlt().solve(r);
        for (Vec3f& p : P) {
            const Eigen::RowVector2d qp = (R2 * p.cast<double>()).transpose();
            Eigen::RowVector2d d = Eigen::RowVector2d::Zero();
            for (Eigen::Index j = 0; j < m; ++j)
                d += c.row(j) * std::exp(-(qp - q.row(j)).squaredNorm() / (kSigmaMm * kSigmaMm));
            p += (R3.transpose() * Vec3(d.x(), d.y(), 0)).cast<float>();
        }
    }
    h.photoRotation_ = R3;
    double sum2 = 0, worst = 0;
    for (int i : used) {
        const double e = (projectPhoto(ibugPoint(i)) - landmarks[static_cast<size_t>(i)]).norm();
        sum2 += e * e;
        worst = std::max(worst, e);
    }
    h.fitRmsPx_ = std::sqrt(sum2 / static_cast<double>(used.size()));
    h.fitMaxPx_ = worst;
    h.pxPerMm_ = s;

    h.face_.uvs.resize(P.size());
    for (size_t v = 0; v < P.size(); ++v) {
        const Vec2 x = projectPhoto(P[v]);
        h.face_.uvs[v] = Vec2f(static_cast<float>((x.x() + 0.5) / photo.width),
                               static_cast<float>((x.y() + 0.5) / photo.height));
    }
    if (hiddenSide != 0) {
        // Mirror twins on the (left-right symmetric) canonical mesh: the nearest vertex to
        // (-x, y, z), found on the rest mesh before the fit.
        for (size_t v = 0; v < P.size(); ++v) {
            const Vec3f& a = canonical[v];
            if (a.x() * static_cast<float>(hiddenSide) < 1.f) continue;
            const Vec3f m(-a.x(), a.y(), a.z());
            size_t best = v;
            float bestD = 1e30f;
            for (size_t u = 0; u < P.size(); ++u)
                if (const float d = (canonical[u] - m).squaredNorm(); d < bestD)
                    bestD = d, best = u;
            h.face_.uvs[v] = h.face_.uvs[best];
        }
    }

    // Colours: skin from the cheeks (between the jaw line and the nose), hair darker.
    {
        std::vector<Vec2> cheeks;
        for (int j : {2, 3, 4, 12, 13, 14})
            cheeks.push_back(0.65 * landmarks[static_cast<size_t>(j)] + 0.35 * landmarks[30]);
        h.skin_ = meanColour(photo, cheeks);
        for (int c = 0; c < 3; ++c)
            h.hair_[static_cast<size_t>(c)] = 0.3f * h.skin_[static_cast<size_t>(c)];
    }

    h.parts_ = buildHeadParts(h.face_, h.controls_);
    // The fitted face is not the canonical one: take the first kernel width that conditions
    // well (the avatar's default first), else the narrowest without the overshoot check.
    const KMeansResult regions = avatarRegions(P, h.controls_);
    bool built = false;
    std::string why;
    for (float w : {0.5f, 0.4f, 0.3f, 0.25f, 0.2f, -0.2f}) {
        RbfParams params;
        params.sigmaWeight = std::abs(w);
        if (w < 0) params.maxAmplification = 0;
        auto rbf = RbfDeformer::build(P, openedIndices, h.controls_, regions, params);
        if (!rbf) {
            why = rbf.error();
            continue;
        }
        h.rbf_ = std::move(*rbf);
        built = true;
        break;
    }
    if (!built) return fail("synthetic head: " + why);
    auto ctrl = [&](Feature f) {
        return P[static_cast<size_t>(h.controls_.vertex[static_cast<int>(f)])];
    };
    h.eyeOpeningMm_ = {ctrl(Feature::REyeBottom).y() - ctrl(Feature::REyeTop).y(),
                       ctrl(Feature::LEyeBottom).y() - ctrl(Feature::LEyeTop).y()};

    const Vec3f mid = 0.5f * (eyeCentre(36) + eyeCentre(42));
    h.origin_ = Vec3f(mid.x(), mid.y(), ibugPoint(30).z() + kPivotBehindNoseMm);
    return h;
}

void SyntheticHead::deform(const HeadExpression& e, std::span<Vec3f> out) const {
    FeatureDisplacements dv = FeatureDisplacements::Zero();
    auto add = [&](Feature f, float x, float y, float z) {
        dv.row(static_cast<int>(f)) += Eigen::RowVector3f(x, y, z);
    };
    const float mo = std::clamp(e.mouthOpen, 0.f, 1.f), sm = std::clamp(e.smile, 0.f, 1.f);
    const float bu = std::clamp(e.browsUp, 0.f, 1.f), ec = std::clamp(e.eyesClosed, 0.f, 1.f);
    // Mouth open: the jaw drops the lower lip, the corners follow a little and come in.
    add(Feature::LipBottom, 0, 14 * mo, 2 * mo);
    add(Feature::LipTop, 0, -1.5f * mo, 0);
    add(Feature::MouthRight, 2 * mo, 4 * mo, 0);
    add(Feature::MouthLeft, -2 * mo, 4 * mo, 0);
    // Smile: corners out, up and back.
    add(Feature::MouthRight, -5 * sm, -4 * sm, 2 * sm);
    add(Feature::MouthLeft, 5 * sm, -4 * sm, 2 * sm);
    add(Feature::LipTop, 0, -1 * sm, 0);
    // Brows up; the upper lids follow a little.
    for (Feature f :
         {Feature::RBrowOuter, Feature::RBrowInner, Feature::LBrowOuter, Feature::LBrowInner})
        add(f, 0, -8 * bu, 0);
    add(Feature::REyeTop, 0, -1.5f * bu, 0);
    add(Feature::LEyeTop, 0, -1.5f * bu, 0);
    // Eyes closed: the upper lid comes down to the lower one.
    add(Feature::REyeTop, 0, ec * std::max(0.f, eyeOpeningMm_[0] - 0.5f), 0);
    add(Feature::LEyeTop, 0, ec * std::max(0.f, eyeOpeningMm_[1] - 0.5f), 0);
    add(Feature::REyeBottom, 0, -0.5f * ec, 0);
    add(Feature::LEyeBottom, 0, -0.5f * ec, 0);
    rbf_.deform(dv, out);
}

std::array<Vec3, kFeatureCount> SyntheticHead::featurePoints(const HeadExpression& e) const {
    std::array<Vec3f, 468> buf;  // no heap: the canonical mesh's size
    deform(e, std::span<Vec3f>(buf.data(), face_.positions.size()));
    std::array<Vec3, kFeatureCount> out;
    for (int f = 0; f < kFeatureCount; ++f) {
        const Ibug68Source src = kFeatureFromIbug68[static_cast<size_t>(f)];
        const Vec3f p = 0.5f * (buf[static_cast<size_t>(ibug_[src.a])] +
                                buf[static_cast<size_t>(ibug_[src.b])]);
        out[static_cast<size_t>(f)] = (p - origin_).cast<double>();
    }
    return out;
}

std::array<Eigen::Vector2d, kFeatureCount> SyntheticHead::project(const Pose& pose,
                                                                  const HeadExpression& e,
                                                                  double focalPx, int width,
                                                                  int height) const {
    const double cx = (width - 1) * 0.5, cy = (height - 1) * 0.5;
    std::array<Eigen::Vector2d, kFeatureCount> out;
    const auto pts = featurePoints(e);
    for (int f = 0; f < kFeatureCount; ++f) {
        const Vec3 c = pose.toCamera(pts[static_cast<size_t>(f)]);
        if (c.z() <= 1e-6) {
            out[static_cast<size_t>(f)].setConstant(std::numeric_limits<double>::quiet_NaN());
            continue;
        }
        out[static_cast<size_t>(f)] = {focalPx * c.x() / c.z() + cx, focalPx * c.y() / c.z() + cy};
    }
    return out;
}

// ----------------------------------------------------------------------------- drawing

struct SyntheticHeadRenderer::Vertex {
    float pos[3];
    float normal[3];
    float uv[2];
    float mat[4];  // photo, skin, hair, teeth; the rest is the mouth's dark red
};

namespace {

const char* kVertexShader = R"(#version 300 es
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
layout(location = 3) in vec4 aMat;
uniform mat4 uMvp;
uniform mat3 uRot;
out vec3 vNormal;
out vec2 vUv;
out vec4 vMat;
void main() {
    gl_Position = uMvp * vec4(aPos, 1.0);
    vNormal = uRot * aNormal;
    vUv = aUv;
    vMat = aMat;
}
)";

// Lambert from the camera's direction: a face square to the camera keeps the photo's colour.
const char* kFragmentShader = R"(#version 300 es
precision mediump float;
in vec3 vNormal;
in vec2 vUv;
in vec4 vMat;
uniform sampler2D uPhoto;
uniform vec3 uSkin;
uniform vec3 uHair;
uniform float uLight;
out vec4 fragColor;
void main() {
    vec3 photo = texture(uPhoto, vUv).rgb;
    float rest = max(0.0, 1.0 - vMat.x - vMat.y - vMat.z - vMat.w);
    vec3 albedo = photo * vMat.x + uSkin * vMat.y + uHair * vMat.z + vec3(0.86, 0.83, 0.76) * vMat.w
                + vec3(0.22, 0.06, 0.06) * rest;
    vec3 n = normalize(vNormal);
    float shade = 0.55 + 0.45 * max(0.0, -n.z);
    fragColor = vec4(min(albedo * shade * uLight, vec3(1.0)), 1.0);
}
)";

const char* kBackdropVertex = R"(#version 300 es
out float vY;
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
    vY = p.y;
    gl_Position = vec4(p, 0.999, 1.0);
}
)";

// A soft grey-blue gradient with faint bands: not skin, not black, a little texture for LK.
const char* kBackdropFragment = R"(#version 300 es
precision mediump float;
in float vY;
uniform float uLight;
out vec4 fragColor;
void main() {
    float t = 0.5 + 0.5 * vY;
    vec3 c = mix(vec3(0.28, 0.31, 0.36), vec3(0.44, 0.48, 0.54), t);
    c *= 0.96 + 0.04 * sin(gl_FragCoord.x * 0.07) * sin(gl_FragCoord.y * 0.05);
    fragColor = vec4(min(c * uLight, vec3(1.0)), 1.0);
}
)";

}  // namespace

Result<std::unique_ptr<SyntheticHeadRenderer>> SyntheticHeadRenderer::create(
    const SyntheticHead& head, const RgbImage& photo) {
    std::unique_ptr<SyntheticHeadRenderer> r(new SyntheticHeadRenderer());
    r->head_ = &head;
    auto program = buildProgram("synthetic head", kVertexShader, kFragmentShader);
    if (!program) return fail(program.error());
    r->program_ = *program;
    auto backdrop = buildProgram("synthetic backdrop", kBackdropVertex, kBackdropFragment);
    if (!backdrop) return fail(backdrop.error());
    r->backdropProgram_ = *backdrop;
    r->uMvp_ = glGetUniformLocation(r->program_, "uMvp");
    r->uRot_ = glGetUniformLocation(r->program_, "uRot");
    r->uLight_ = glGetUniformLocation(r->program_, "uLight");
    r->uSkin_ = glGetUniformLocation(r->program_, "uSkin");
    r->uHair_ = glGetUniformLocation(r->program_, "uHair");
    r->uPhoto_ = glGetUniformLocation(r->program_, "uPhoto");
    r->uBackLight_ = glGetUniformLocation(r->backdropProgram_, "uLight");

    glGenTextures(1, &r->texture_);
    glBindTexture(GL_TEXTURE_2D, r->texture_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, photo.width, photo.height, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 photo.pixels.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

    const Mesh& face = head.face();
    const HeadParts& parts = head.parts();
    const size_t nFace = face.positions.size();
    const size_t n = nFace + parts.shellRest.size();
    r->drawIndices_ = face.indices;
    r->drawIndices_.insert(r->drawIndices_.end(), parts.shellIndices.begin(),
                           parts.shellIndices.end());
    r->deformed_.assign(nFace, Vec3f::Zero());
    r->positions_.assign(n, Vec3f::Zero());
    r->normals_.assign(n, Vec3f::Zero());
    r->faceVertices_.assign(n, Vertex{});
    // The back of the head: skin, turning to hair above the plane through the forehead top
    // and the nape (as the avatar's hair line).
    const Vec3f hn(parts.hairPlane.x(), parts.hairPlane.y(), parts.hairPlane.z());
    for (size_t v = 0; v < n; ++v) {
        Vertex& out = r->faceVertices_[v];
        if (v < nFace) {
            out.uv[0] = face.uvs[v].x();
            out.uv[1] = face.uvs[v].y();
            out.mat[0] = 1;
        } else {
            const Vec3f& p = parts.shellRest[v - nFace];
            const float hair = std::clamp((hn.dot(p) - parts.hairPlane.w() + 4.f) / 12.f, 0.f, 1.f);
            out.mat[1] = 1 - hair;
            out.mat[2] = hair;
        }
    }
    glGenVertexArrays(1, &r->faceVao_);
    glBindVertexArray(r->faceVao_);
    glGenBuffers(1, &r->faceVbo_);
    glBindBuffer(GL_ARRAY_BUFFER, r->faceVbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(Vertex)), nullptr,
                 GL_DYNAMIC_DRAW);
    auto attributes = [] {
        const GLsizei stride = sizeof(Vertex);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<void*>(offsetof(Vertex, pos)));
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<void*>(offsetof(Vertex, normal)));
        glEnableVertexAttribArray(2);
        glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<void*>(offsetof(Vertex, uv)));
        glEnableVertexAttribArray(3);
        glVertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<void*>(offsetof(Vertex, mat)));
    };
    attributes();
    glGenBuffers(1, &r->faceIbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->faceIbo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(r->drawIndices_.size() * 4),
                 r->drawIndices_.data(), GL_STATIC_DRAW);
    r->faceIndexCount_ = static_cast<int>(r->drawIndices_.size());

    // Static parts: ears (skin), neck (skin), mouth interior (dark red, teeth).
    std::vector<Vertex> pv;
    std::vector<uint32_t> pi;
    auto addPart = [&](const Part& part, float skinShade) {
        const auto base = static_cast<uint32_t>(pv.size());
        for (const PartVertex& v : part.vertices) {
            Vertex o{};
            for (int k = 0; k < 3; ++k) {
                o.pos[k] = v.pos[k];
                o.normal[k] = v.normal[k];
            }
            o.mat[1] = v.material[0] * skinShade;
            o.mat[2] = v.material[1];
            o.mat[3] = v.material[3];
            pv.push_back(o);
        }
        for (uint32_t i : part.indices) pi.push_back(base + i);
    };
    addPart(parts.ears, 0.95f);
    addPart(parts.neck, 0.85f);
    addPart(parts.mouth, 1.f);
    glGenVertexArrays(1, &r->partsVao_);
    glBindVertexArray(r->partsVao_);
    glGenBuffers(1, &r->partsVbo_);
    glBindBuffer(GL_ARRAY_BUFFER, r->partsVbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(pv.size() * sizeof(Vertex)), pv.data(),
                 GL_STATIC_DRAW);
    attributes();
    glGenBuffers(1, &r->partsIbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->partsIbo_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(pi.size() * 4), pi.data(),
                 GL_STATIC_DRAW);
    r->partsIndexCount_ = static_cast<int>(pi.size());
    glBindVertexArray(0);
    glGenVertexArrays(1, &r->backdropVao_);  // the backdrop's corners come from gl_VertexID
    if (auto e = glErrors("synthetic head: upload"); !e.empty()) return fail(e);
    return r;
}

SyntheticHeadRenderer::~SyntheticHeadRenderer() {
    glDeleteProgram(program_);
    glDeleteProgram(backdropProgram_);
    glDeleteTextures(1, &texture_);
    const GLuint buffers[] = {faceVbo_, faceIbo_, partsVbo_, partsIbo_};
    glDeleteBuffers(4, buffers);
    const GLuint arrays[] = {faceVao_, partsVao_, backdropVao_};
    glDeleteVertexArrays(3, arrays);
}

Status SyntheticHeadRenderer::draw(const View& view) {
    const SyntheticHead& head = *head_;
    const Mesh& face = head.face();
    const HeadParts& parts = head.parts();
    const size_t nFace = face.positions.size();

    // Deformed face, the shell following its edge, normals over both.
    head.deform(view.expression, deformed_);
    for (size_t v = 0; v < nFace; ++v) positions_[v] = deformed_[v];
    for (size_t k = 0; k < parts.shellRest.size(); ++k) {
        const auto parent = static_cast<size_t>(parts.shellParent[k]);
        positions_[nFace + k] = parts.shellRest[k] +
                                parts.shellFollow[k] * (deformed_[parent] - face.positions[parent]);
    }
    computeNormals(positions_, drawIndices_, normals_);
    for (size_t v = 0; v < positions_.size(); ++v) {
        Vertex& o = faceVertices_[v];
        for (int k = 0; k < 3; ++k) {
            o.pos[k] = positions_[v][k];
            o.normal[k] = normals_[v][k];
        }
    }

    // Model (model frame -> head frame -> camera) and the pinhole as a GL projection: x
    // right, y down (so NDC y is flipped), w = z; principal point at the viewport centre.
    const Eigen::Matrix3f R = view.pose.R.cast<float>();
    Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
    model.topLeftCorner<3, 3>() = R;
    model.topRightCorner<3, 1>() = view.pose.T.cast<float>() - R * head.origin();
    const float n = 20.f, f = 5000.f;
    const auto fx = static_cast<float>(2 * view.focalPx / view.width);
    const auto fy = static_cast<float>(2 * view.focalPx / view.height);
    Eigen::Matrix4f proj;
    proj << fx, 0, 0, 0,                                //
        0, -fy, 0, 0,                                   //
        0, 0, (f + n) / (f - n), -2 * f * n / (f - n),  //
        0, 0, 1, 0;
    const Eigen::Matrix4f mvp = proj * model;

    glViewport(0, 0, view.width, view.height);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    if (view.backdrop) {
        glClearDepthf(1.f);
        glClear(GL_DEPTH_BUFFER_BIT);
        glDepthMask(GL_FALSE);
        glUseProgram(backdropProgram_);
        glUniform1f(uBackLight_, view.light);
        glBindVertexArray(backdropVao_);
        glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
        glDepthMask(GL_TRUE);
    }

    glUseProgram(program_);
    glUniformMatrix4fv(uMvp_, 1, GL_FALSE, mvp.data());
    glUniformMatrix3fv(uRot_, 1, GL_FALSE, R.data());
    glUniform1f(uLight_, view.light);
    glUniform3f(uSkin_, head.skin()[0], head.skin()[1], head.skin()[2]);
    glUniform3f(uHair_, head.hair()[0], head.hair()[1], head.hair()[2]);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glUniform1i(uPhoto_, 0);

    glBindVertexArray(faceVao_);
    glBindBuffer(GL_ARRAY_BUFFER, faceVbo_);
    glBufferSubData(GL_ARRAY_BUFFER, 0,
                    static_cast<GLsizeiptr>(faceVertices_.size() * sizeof(Vertex)),
                    faceVertices_.data());
    glDrawElements(GL_TRIANGLES, faceIndexCount_, GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(partsVao_);
    glDrawElements(GL_TRIANGLES, partsIndexCount_, GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
    if (auto e = glErrors("synthetic head: draw"); !e.empty()) return fail(e);
    return {};
}

}  // namespace am::hal
