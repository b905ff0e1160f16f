#include "render/avatar_geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace am::render {

namespace {

constexpr float kPi = std::numbers::pi_v<float>;

const Vec4f kSkin(1, 0, 0, 0);
const Vec4f kHair(0, 1, 0, 0);
const Vec4f kTeeth(0, 0, 0, 1);
const Vec4f kOther(0, 0, 0, 0);

// Appends a latitude-longitude ellipsoid (centre c, radii r); poles on the head's y axis.
// `keep(p)` filters triangles (all three corners kept). Triangles face outward.
template <class Keep, class Material>
void addEllipsoid(Part& part, const Vec3f& c, const Vec3f& r, int rings, int segments, Keep keep,
                  Material material) {
    const uint32_t base = static_cast<uint32_t>(part.vertices.size());
    for (int i = 0; i <= rings; ++i) {
        const float theta = kPi * static_cast<float>(i) / static_cast<float>(rings);
        for (int j = 0; j <= segments; ++j) {
            const float phi = 2 * kPi * static_cast<float>(j) / static_cast<float>(segments);
            const Vec3f u(std::sin(theta) * std::cos(phi), -std::cos(theta),
                          std::sin(theta) * std::sin(phi));
            const Vec3f p = c + r.cwiseProduct(u);
            const Vec3f n = u.cwiseQuotient(r).normalized();
            part.vertices.push_back({p, n, material(p)});
        }
    }
    auto id = [&](int i, int j) { return base + static_cast<uint32_t>(i * (segments + 1) + j); };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const std::array<std::array<uint32_t, 3>, 2> tris = {
                {{id(i, j), id(i + 1, j), id(i + 1, j + 1)},
                 {id(i, j), id(i + 1, j + 1), id(i, j + 1)}}};
            for (auto t : tris) {
                const Vec3f& a = part.vertices[t[0]].pos;
                const Vec3f& b = part.vertices[t[1]].pos;
                const Vec3f& d = part.vertices[t[2]].pos;
                if (!keep(a) || !keep(b) || !keep(d)) continue;
                const Vec3f n = (b - a).cross(d - a);
                if (n.squaredNorm() < 1e-12f) continue;  // degenerate at the poles
                if (n.dot((a + b + d) / 3.f - c) < 0) std::swap(t[1], t[2]);
                part.indices.insert(part.indices.end(), t.begin(), t.end());
            }
        }
}

float smoothstep01(float t) {
    t = std::clamp(t, 0.f, 1.f);
    return t * t * (3 - 2 * t);
}

// The skull ellipsoid the back of the head blends into (head frame, mm).
const Vec3f kSkullCentre(0, -10, 20);
const Vec3f kSkullRadii(80, 110, 105);

// The face's outer edge, in order: the longest boundary loop (the eyes and the mouth are holes
// too), following next[a] = b for each boundary edge a -> b of the face's winding.
std::vector<int> outerEdge(const Mesh& face) {
    const auto boundary = boundaryEdges(face.indices);
    std::vector<int> loop;
    std::vector<int> next(face.positions.size(), -1);
    for (auto [a, b] : boundary) next[a] = b;
    std::vector<bool> seen(face.positions.size(), false);
    for (auto [a, b] : boundary) {
        if (seen[a]) continue;
        std::vector<int> candidate;
        for (int v = a; v >= 0 && !seen[v]; v = next[v]) {
            seen[v] = true;
            candidate.push_back(v);
        }
        if (candidate.size() > loop.size()) loop = std::move(candidate);
    }
    return loop;
}

// Back of the head: from each outer-edge vertex b_i a meridian from its direction u_i
// (seen from the skull centre) to the back pole, its radius blending from |b_i - c| into
// the skull ellipsoid's over the first kShellBlendShare of the way.
void addBackOfHead(HeadParts& h, const Mesh& face, const std::vector<int>& loop) {
    constexpr int kRings = 18;
    constexpr float kShellBlendShare = 0.45f;
    h.skullCentre = kSkullCentre;
    h.skullRadii = kSkullRadii;
    const Vec3f& sc = h.skullCentre;
    const Vec3f& sr = h.skullRadii;
    auto ellipsoidRadius = [&](const Vec3f& d) { return 1.f / d.cwiseQuotient(sr).norm(); };
    const Vec3f pole = Vec3f::UnitZ();
    const int faceCount = face.vertexCount();
    const int m = static_cast<int>(loop.size());
    auto shellId = [&](int i, int k) -> uint32_t {  // k = 0 is the face vertex itself
        if (k == 0) return static_cast<uint32_t>(loop[i]);
        if (k == kRings) return static_cast<uint32_t>(faceCount + m * (kRings - 1));  // pole
        return static_cast<uint32_t>(faceCount + i * (kRings - 1) + (k - 1));
    };
    for (int i = 0; i < m; ++i) {
        const Vec3f b = face.positions[loop[i]];
        const Vec3f u = (b - sc).normalized();
        const float excess = (b - sc).norm() - ellipsoidRadius(u);
        const float angle = std::acos(std::clamp(u.dot(pole), -1.f, 1.f));
        for (int k = 1; k < kRings; ++k) {
            const float t = static_cast<float>(k) / kRings;
            // slerp(u, pole, t)
            const float s0 = std::sin((1 - t) * angle), s1 = std::sin(t * angle),
                        sa = std::sin(angle);
            const Vec3f d = sa > 1e-5f ? Vec3f((s0 * u + s1 * pole) / sa) : pole;
            const float blend = 1.f - smoothstep01(t / kShellBlendShare);
            h.shellRest.push_back(sc + (ellipsoidRadius(d) + excess * blend) * d);
            h.shellParent.push_back(loop[i]);
            h.shellFollow.push_back(blend);
        }
    }
    h.shellRest.push_back(sc + sr.z() * pole);
    h.shellParent.push_back(loop[0]);
    h.shellFollow.push_back(0.f);
    for (int i = 0; i < m; ++i) {
        const int j = (i + 1) % m;  // the face runs loop[i] -> loop[j]; the shell runs back
        for (int k = 0; k < kRings; ++k) {
            const uint32_t a0 = shellId(i, k), b0 = shellId(j, k), a1 = shellId(i, k + 1),
                           b1 = shellId(j, k + 1);
            h.shellIndices.insert(h.shellIndices.end(), {b0, a0, a1});
            if (k + 1 < kRings) h.shellIndices.insert(h.shellIndices.end(), {b0, a1, b1});
        }
    }
}

// Ears: flat ellipsoids on the sides, just behind the cheeks' extremes (MediaPipe vertices
// 234 and 454), at the height between the outer eye corner and the nose tip.
void addEars(HeadParts& h, const Mesh& face, const FeatureMap& fm) {
    constexpr int kRightCheek = 234, kLeftCheek = 454;
    const Vec3f kEarRadii(7, 28, 15);
    constexpr float kEarBehindCheekMm = 12;
    auto P = [&](Feature f) { return face.positions[fm.vertex[static_cast<int>(f)]]; };
    const float earY = 0.5f * (P(Feature::REyeOuter).y() + P(Feature::NoseTip).y());
    for (int side : {-1, 1}) {
        const Vec3f cheek = face.positions[side < 0 ? kRightCheek : kLeftCheek];
        addEllipsoid(
            h.ears, Vec3f(cheek.x() - side * 1.f, earY, cheek.z() + kEarBehindCheekMm), kEarRadii,
            16, 24, [](const Vec3f&) { return true; }, [](const Vec3f&) { return kSkin; });
    }
}

// Hair: a smooth shell over the skull ellipsoid (which the back of the head blends
// into), cut in the shader at a plane through the top of the forehead (MediaPipe vertex 10)
// and the nape, and grown until it covers every face and shell vertex above the plane (less
// the fringe's dip) by 2 mm, so that no skin pokes through it.
void addHair(HeadParts& h, const Mesh& face) {
    constexpr int kForeheadTop = 10;
    constexpr float kFringeDipMm = 6.f, kCoverMm = 2.f;
    const Vec3f& sc = h.skullCentre;
    const Vec3f& sr = h.skullRadii;
    const Vec3f forehead = face.positions[kForeheadTop] + Vec3f(0, 6, 0);
    const Vec3f nape(0, sc.y() + 0.5f * sr.y(), sc.z() + 0.9f * sr.z());
    const Vec3f along = (nape - forehead).normalized();
    Vec3f n = Vec3f::UnitX().cross(along).normalized();
    const Vec3f top = sc - Vec3f(0, sr.y(), 0);
    if (n.dot(top - forehead) < 0) n = -n;
    h.hairPlane = Vec4f(n.x(), n.y(), n.z(), n.dot(forehead));
    // Set back so that its front hugs the top of the forehead (no visor at 45 degrees).
    const Vec3f hc = sc + Vec3f(0, -3, 12);
    Vec3f hr = sr + Vec3f(7, 8, 0);
    float grow = 1.f;
    auto cover = [&](const Vec3f& p) {
        if (n.dot(p) < h.hairPlane.w() - kFringeDipMm) return;
        const Vec3f q = (p - hc).cwiseQuotient(hr);
        // The point 2 mm further out along its direction from the centre.
        const float k = q.norm() * (1.f + kCoverMm / std::max(1.f, (p - hc).norm()));
        grow = std::max(grow, k);
    };
    for (const Vec3f& p : face.positions) cover(p);
    for (const Vec3f& p : h.shellRest) cover(p);
    hr *= grow;
    h.hairGrow = grow;
    addEllipsoid(
        h.hair, hc, hr, 64, 96, [](const Vec3f&) { return true; },
        [](const Vec3f&) { return kHair; });
}

// Neck: a vertical elliptic tube from inside the skull down out of the picture, the throat
// well behind the mouth.
void addNeck(HeadParts& h) {
    const Vec3f& sc = h.skullCentre;
    const Vec3f axis(0, 0, sc.z() + 28);
    const float rx = 54.f, rz = 52.f;
    const float y0 = sc.y() + 60.f, y1 = sc.y() + 330.f;
    const int segments = 48, rows = 8;
    const uint32_t base = 0;
    for (int i = 0; i <= rows; ++i)
        for (int j = 0; j <= segments; ++j) {
            const float phi = 2 * kPi * static_cast<float>(j) / segments;
            const float y = y0 + (y1 - y0) * static_cast<float>(i) / rows;
            const Vec3f p(rx * std::cos(phi), y, axis.z() + rz * std::sin(phi));
            const Vec3f n = Vec3f(std::cos(phi) / rx, 0, std::sin(phi) / rz).normalized();
            h.neck.vertices.push_back({p, n, kSkin});
        }
    auto id = [&](int i, int j) { return base + static_cast<uint32_t>(i * (segments + 1) + j); };
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < segments; ++j) {
            std::array<std::array<uint32_t, 3>, 2> tris = {
                {{id(i, j), id(i + 1, j), id(i + 1, j + 1)},
                 {id(i, j), id(i + 1, j + 1), id(i, j + 1)}}};
            for (auto t : tris) {
                const Vec3f& a = h.neck.vertices[t[0]].pos;
                const Vec3f& b = h.neck.vertices[t[1]].pos;
                const Vec3f& d = h.neck.vertices[t[2]].pos;
                const Vec3f mid = (a + b + d) / 3.f;
                if ((b - a).cross(d - a).dot(Vec3f(mid.x(), 0, mid.z() - axis.z())) < 0)
                    std::swap(t[1], t[2]);
                h.neck.indices.insert(h.neck.indices.end(), t.begin(), t.end());
            }
        }
}

// Eyeballs behind the eye openings: front pole 1 mm behind the middle of the lids; the lids
// open 0.6 mm below the top lid's vertex and close 1.5 mm above the bottom one's.
void addEyes(HeadParts& h, const Mesh& face, const FeatureMap& fm) {
    constexpr float kBehindLidsMm = 1.f, kLidOpenMm = 0.6f, kLidClosedMm = 1.5f;
    auto P = [&](Feature f) { return face.positions[fm.vertex[static_cast<int>(f)]]; };
    h.eyeRadii = Vec3f(12.5f, 12.f, 12.f);
    const std::array<std::array<Feature, 4>, 2> eyes = {
        {{Feature::REyeOuter, Feature::REyeInner, Feature::REyeTop, Feature::REyeBottom},
         {Feature::LEyeOuter, Feature::LEyeInner, Feature::LEyeTop, Feature::LEyeBottom}}};
    for (int e = 0; e < 2; ++e) {
        const Vec3f top = P(eyes[e][2]), bottom = P(eyes[e][3]);
        Vec3f c = 0.25f * (P(eyes[e][0]) + P(eyes[e][1]) + top + bottom);
        c.z() = 0.5f * (top.z() + bottom.z()) + kBehindLidsMm + h.eyeRadii.z();
        h.eyeCentre[e] = c;
        h.lidOpenY[e] = top.y() - c.y() - kLidOpenMm;
        h.lidClosedY[e] = bottom.y() - c.y() + kLidClosedMm;
        addEllipsoid(
            h.eyes, c, h.eyeRadii, 24, 32, [](const Vec3f&) { return true; },
            [](const Vec3f&) { return kOther; });
    }
}

// Mouth interior: the back of an ellipsoid behind the lips, facing inward, the upper and
// lower teeth as white bands at its front.
void addMouth(HeadParts& h, const Mesh& face, const FeatureMap& fm) {
    auto P = [&](Feature f) { return face.positions[fm.vertex[static_cast<int>(f)]]; };
    const Vec3f mouthMid = 0.25f * (P(Feature::MouthRight) + P(Feature::MouthLeft) +
                                    P(Feature::LipTop) + P(Feature::LipBottom));
    const Vec3f c = mouthMid + Vec3f(0, 4, 17);
    const Vec3f r(0.47f * (P(Feature::MouthLeft) - P(Feature::MouthRight)).norm(), 18, 14);
    const float cut = c.z() - 7;
    addEllipsoid(
        h.mouth, c, r, 24, 32, [&](const Vec3f& p) { return p.z() >= cut; },
        [&](const Vec3f& p) {
            const float dy = p.y() - c.y();
            const bool front = p.z() < c.z() - 1;
            return front && (dy < -0.1f * r.y() || dy > 0.45f * r.y()) ? kTeeth : kOther;
        });
    for (PartVertex& v : h.mouth.vertices) v.normal = -v.normal;
    for (size_t t = 0; t + 2 < h.mouth.indices.size(); t += 3)
        std::swap(h.mouth.indices[t + 1], h.mouth.indices[t + 2]);
}

}  // namespace

HeadParts buildHeadParts(const Mesh& face, const FeatureMap& fm) {
    HeadParts h;
    addBackOfHead(h, face, outerEdge(face));
    addEars(h, face, fm);
    addHair(h, face);
    addNeck(h);
    addEyes(h, face, fm);
    addMouth(h, face, fm);
    // The point the head turns about (low in the skull, over the neck) and the one it looks
    // from.
    const Vec3f& sc = h.skullCentre;
    const Vec3f& sr = h.skullRadii;
    h.pivot = Vec3f(0, sc.y() + 0.45f * sr.y(), sc.z());
    h.lookCentre = Vec3f(0, sc.y() + 5, sc.z());
    return h;
}

}  // namespace am::render
