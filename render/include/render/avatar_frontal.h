// The landmark way of finding an avatar's feature points (docs/avatars.md, `avatar-tool
// prepare-avatar` without marker nodes or --features): a frontal picture of the rest mesh,
// drawn in software, and the frontal camera's rays from picture points back onto the mesh.
// The 68-point landmark fit between the two is vision's; the tool joins them.
//
// Software, not GL: the tool runs offline on the host or the board, where it may have no
// EGL display or render node to open, and the picture is the same on every machine (no
// driver's rasterisation rules or shader precision decide which vertex a point lands on).
#pragma once

#include <span>
#include <vector>

#include "core/image.h"
#include "core/result.h"
#include "render/avatar_asset.h"
#include "render/mesh.h"

namespace am::render {

// An orthographic camera looking at the face (along the head frame's +z, from -z): head
// (x, y) in mm to picture pixels, pixel centres at integer coordinates (as vision's points).
struct FrontalView {
    int width = 0;
    int height = 0;
    float pxPerMm = 1;
    Vec2f centreMm = Vec2f::Zero();  // the head-frame (x, y) at the picture's centre

    Vec2f toPixel(const Vec3f& p) const {
        return {0.5f * float(width - 1) + pxPerMm * (p.x() - centreMm.x()),
                0.5f * float(height - 1) + pxPerMm * (p.y() - centreMm.y())};
    }
    // The head-frame (x, y) of the ray through a picture point.
    Vec2f toHead(const Vec2f& px) const {
        return {centreMm.x() + (px.x() - 0.5f * float(width - 1)) / pxPerMm,
                centreMm.y() + (px.y() - 0.5f * float(height - 1)) / pxPerMm};
    }
};

// The view whose picture (width x height) holds the box of `positions` (x, y), centred, its
// larger side `fill` of the picture's matching side.
FrontalView frameFrontal(std::span<const Vec3f> positions, int width, int height,
                         float fill = 0.9f);

// The mesh drawn through `view` (software z-buffer): each material's linear base colour times
// its sRGB base-colour texture (bilinear, repeating), lit by one white light from the viewer
// and a little above it with an ambient share, written as sRGB, on a mid-grey background.
// Opaque: alpha is not drawn.
RgbImage drawFrontal(const AvatarAsset& mesh, const FrontalView& view);

// Where one picture point's ray lands on the face.
struct FrontalHit {
    int vertex = -1;  // the mesh's vertex there (the asset's numbering)
    // Head frame, mm: where the ray meets the face; the vertex's position when it passes by.
    Vec3f point = Vec3f::Zero();
    // 0 when the ray meets the face; else how far (mm, across the ray) the vertex taken is from
    // it.
    float offMm = 0;
};

// For each picture point, the frontal ray's nearest front-facing triangle of the face and the
// face's vertex nearest to where the ray meets it. The face is the connected part of the mesh
// (joined by triangles, vertices that share a position welded) that the most of the points'
// rays meet first: an eyeball, a socket or a hair cap in front of a point is not it. A ray
// that passes by the face (through an eye or mouth opening, as the lids' and lips' points on
// the opening's rim often do, or beyond the face's outline) takes the visible vertex of the
// face nearest to it in the picture. Fails when no point's ray meets the mesh.
Result<std::vector<FrontalHit>> castFrontal(const AvatarAsset& mesh, const FrontalView& view,
                                            std::span<const Vec2f> points);

}  // namespace am::render
