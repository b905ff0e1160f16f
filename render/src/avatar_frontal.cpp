#include "render/avatar_frontal.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "raster.h"
#include "weld.h"

namespace am::render {
namespace {

// The light of the frontal picture: from the viewer (-z) and a little above (-y), white, with
// an ambient share so that the sides of the face keep their colour. The cascade reads gradient
// orientations, so what matters is that the brows, eyes, nose and lips show as they would in
// a photo lit from the front.
const Vec3f kTowardLight = Vec3f(0.f, -0.35f, -1.f).normalized();
constexpr float kAmbient = 0.35f;
constexpr float kDiffuse = 0.65f;
constexpr float kBackgroundLinear = 0.2f;  // mid grey once written as sRGB (123)
// The firmware's shader works with gamma 2.2 (avatar_shaders.cpp); so does this picture.
constexpr float kGamma = 2.2f;
// A vertex of the face is visible when nothing of the face lies this much nearer the viewer
// at its pixel: the vertices on an opening's rim are seen at the edge of their triangles.
constexpr float kVisibleToleranceMm = 1.5f;

constexpr float kInf = std::numeric_limits<float>::infinity();

// sRGB texture (rows top first, (0, 0) the top left corner), bilinear and repeating, as linear
// RGB.
Vec3f sampleLinear(const AvatarAssetTexture& t, const Vec2f& uv) {
    const int w = int(t.width), h = int(t.height);
    const float fx = uv.x() * float(w) - 0.5f, fy = uv.y() * float(h) - 0.5f;
    const float ix = std::floor(fx), iy = std::floor(fy);
    const float ax = fx - ix, ay = fy - iy;
    auto wrap = [](long v, int n) { return int(((v % n) + n) % n); };
    Vec3f out = Vec3f::Zero();
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            const int x = wrap(long(ix) + dx, w), y = wrap(long(iy) + dy, h);
            const uint8_t* p = &t.rgba[4 * (size_t(y) * size_t(w) + size_t(x))];
            const float weight = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
            for (int c = 0; c < 3; ++c) out[c] += weight * std::pow(float(p[c]) / 255.f, kGamma);
        }
    return out;
}

uint8_t toSrgb8(float linear) {
    const float v = std::pow(std::clamp(linear, 0.f, 1.f), 1.f / kGamma);
    return static_cast<uint8_t>(std::lround(255.f * v));
}

// Triangle t of the welded mesh, its corners' positions.
struct Tri {
    Vec3f p[3];
};
Tri triangle(const Welded& w, size_t t) {
    return {{w.positions[w.triangles[3 * t]], w.positions[w.triangles[3 * t + 1]],
             w.positions[w.triangles[3 * t + 2]]}};
}

// Facing the viewer: the outward normal (counter-clockwise seen from outside, glTF's winding,
// which the head frame keeps) points toward -z.
bool frontFacing(const Tri& t) {
    return (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).z() < 0.f;
}

// Where the frontal ray through head (x, y) meets the triangle: its z, or infinity.
float rayDepth(const Tri& t, const Vec2f& xy) {
    const Vec2f a = t.p[0].head<2>(), b = t.p[1].head<2>(), c = t.p[2].head<2>();
    const float area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (!(std::abs(area) > 1e-12f)) return kInf;
    const float l1 = ((xy - a).x() * (c - a).y() - (xy - a).y() * (c - a).x()) / area;
    const float l2 = ((b - a).x() * (xy - a).y() - (b - a).y() * (xy - a).x()) / area;
    const float l0 = 1.f - l1 - l2;
    if (l0 < 0 || l1 < 0 || l2 < 0) return kInf;
    return l0 * t.p[0].z() + l1 * t.p[1].z() + l2 * t.p[2].z();
}

// The nearest front-facing triangle the ray through head (x, y) meets, among those of part
// `only` (-1: any): its index and depth, or -1.
std::pair<int, float> firstHit(const Welded& w, const std::vector<int>& part, int only,
                               const Vec2f& xy) {
    int best = -1;
    float bestZ = kInf;
    for (size_t t = 0; 3 * t + 2 < w.triangles.size(); ++t) {
        if (only >= 0 && part[w.triangles[3 * t]] != only) continue;
        const Tri tri = triangle(w, t);
        if (!frontFacing(tri)) continue;
        const float z = rayDepth(tri, xy);
        if (z < bestZ) {
            bestZ = z;
            best = static_cast<int>(t);
        }
    }
    return {best, bestZ};
}

}  // namespace

FrontalView frameFrontal(std::span<const Vec3f> positions, int width, int height, float fill) {
    FrontalView view;
    view.width = width;
    view.height = height;
    if (positions.empty()) return view;
    Vec3f lo = positions[0], hi = lo;
    for (const Vec3f& p : positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const float w = std::max(hi.x() - lo.x(), 1e-3f), h = std::max(hi.y() - lo.y(), 1e-3f);
    view.pxPerMm = fill * std::min(float(width) / w, float(height) / h);
    view.centreMm = {0.5f * (lo.x() + hi.x()), 0.5f * (lo.y() + hi.y())};
    return view;
}

RgbImage drawFrontal(const AvatarAsset& mesh, const FrontalView& view) {
    RgbImage img;
    img.width = std::max(view.width, 0);
    img.height = std::max(view.height, 0);
    img.pixels.assign(size_t(img.width) * size_t(img.height) * 3, toSrgb8(kBackgroundLinear));
    std::vector<float> depth(size_t(img.width) * size_t(img.height), kInf);
    for (const AvatarAssetDraw& d : mesh.draws) {
        if (d.material >= mesh.materials.size()) continue;
        const AvatarAssetMaterial& m = mesh.materials[d.material];
        const AvatarAssetTexture* tex = m.texture >= 0 &&
                                                size_t(m.texture) < mesh.textures.size() &&
                                                !mesh.textures[size_t(m.texture)].rgba.empty()
                                            ? &mesh.textures[size_t(m.texture)]
                                            : nullptr;
        for (size_t t = 0; t + 2 < d.indices.size(); t += 3) {
            const uint32_t ids[3] = {d.indices[t], d.indices[t + 1], d.indices[t + 2]};
            Vec2f q[3];
            for (int k = 0; k < 3; ++k) q[k] = view.toPixel(mesh.positions[ids[k]]);
            rasterise(q, img.width, img.height, 0.0f, [&](int x, int y, const float* b) {
                float z = 0;
                for (int k = 0; k < 3; ++k) z += b[k] * mesh.positions[ids[k]].z();
                const size_t at = size_t(y) * size_t(img.width) + size_t(x);
                if (z >= depth[at]) return;
                depth[at] = z;
                Vec3f n = Vec3f::Zero();
                Vec2f uv = Vec2f::Zero();
                for (int k = 0; k < 3; ++k) {
                    n += b[k] * mesh.normals[ids[k]];
                    uv += b[k] * mesh.uvs[ids[k]];
                }
                // Seen from the front either way: a surface seen from behind (the inside of
                // a socket) is lit as its front.
                if (n.z() > 0) n = -n;
                Vec3f albedo = m.baseColor.head<3>();
                if (tex) albedo = albedo.cwiseProduct(sampleLinear(*tex, uv));
                const float light =
                    kAmbient + kDiffuse * std::max(0.f, n.normalized().dot(kTowardLight));
                for (int c = 0; c < 3; ++c)
                    img.pixels[3 * at + size_t(c)] = toSrgb8(light * albedo[c]);
            });
        }
    }
    return img;
}

Result<std::vector<FrontalHit>> castFrontal(const AvatarAsset& mesh, const FrontalView& view,
                                            std::span<const Vec2f> points) {
    const Welded w = weldVertices(mesh.positions, mesh.draws);
    const std::vector<int> part = connectedParts(w);
    std::vector<Vec2f> rays;
    for (const Vec2f& p : points) rays.push_back(view.toHead(p));

    // The face: the part the most rays meet first.
    std::vector<int> hits(w.positions.size(), 0);
    int face = -1;
    for (const Vec2f& xy : rays) {
        const int t = firstHit(w, part, -1, xy).first;
        if (t < 0) continue;
        const int p = part[w.triangles[3 * size_t(t)]];
        if (++hits[size_t(p)] > (face < 0 ? 0 : hits[size_t(face)])) face = p;
    }
    if (face < 0) return fail("no fitted point's ray meets the mesh");

    // The face's vertices seen from the front: a z-buffer of its front-facing triangles.
    const int width = view.width, height = view.height;
    std::vector<float> depth(size_t(std::max(width, 0)) * size_t(std::max(height, 0)), kInf);
    for (size_t t = 0; 3 * t + 2 < w.triangles.size(); ++t) {
        if (part[w.triangles[3 * t]] != face) continue;
        const Tri tri = triangle(w, t);
        if (!frontFacing(tri)) continue;
        const Vec2f q[3] = {view.toPixel(tri.p[0]), view.toPixel(tri.p[1]), view.toPixel(tri.p[2])};
        rasterise(q, width, height, 0.0f, [&](int x, int y, const float* b) {
            const float z = b[0] * tri.p[0].z() + b[1] * tri.p[1].z() + b[2] * tri.p[2].z();
            float& d = depth[size_t(y) * size_t(width) + size_t(x)];
            d = std::min(d, z);
        });
    }
    auto visible = [&](const Vec3f& p) {
        const Vec2f px = view.toPixel(p);
        const int x = int(std::lround(px.x())), y = int(std::lround(px.y()));
        if (x < 0 || y < 0 || x >= width || y >= height) return false;
        return p.z() <= depth[size_t(y) * size_t(width) + size_t(x)] + kVisibleToleranceMm;
    };
    // Each welded vertex's first vertex in the asset's numbering.
    std::vector<int> original(w.positions.size(), -1);
    for (size_t v = w.weld.size(); v-- > 0;) original[size_t(w.weld[v])] = static_cast<int>(v);

    std::vector<FrontalHit> out;
    for (const Vec2f& xy : rays) {
        FrontalHit hit;
        const auto [t, z] = firstHit(w, part, face, xy);
        float best = kInf;
        if (t >= 0) {
            hit.point = Vec3f(xy.x(), xy.y(), z);
            for (size_t v = 0; v < w.positions.size(); ++v) {
                if (part[v] != face) continue;
                const float d = (w.positions[v] - hit.point).squaredNorm();
                if (d < best) {
                    best = d;
                    hit.vertex = original[v];
                }
            }
        } else {
            for (size_t v = 0; v < w.positions.size(); ++v) {
                if (part[v] != face || !visible(w.positions[v])) continue;
                const float d = (w.positions[v].head<2>() - xy).squaredNorm();
                if (d < best) {
                    best = d;
                    hit.vertex = original[v];
                }
            }
            if (hit.vertex < 0) return fail("the face has no vertex seen from the front");
            hit.point = mesh.positions[size_t(hit.vertex)];
            hit.offMm = std::sqrt(best);
        }
        out.push_back(hit);
    }
    return out;
}

}  // namespace am::render
