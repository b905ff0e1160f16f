// Vertices that share a position, merged (glTF splits vertices at UV and normal seams): the
// mesh that the preparation's regions, distances along the mesh and the frontal feature
// finding work over.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "render/avatar_asset.h"
#include "render/mesh.h"

namespace am::render {

struct Welded {
    std::vector<Vec3f> positions;
    std::vector<int> weld;            // weld[v]: vertex v's welded vertex
    std::vector<uint32_t> triangles;  // over the welded vertices, degenerate ones dropped
};

Welded weldVertices(std::span<const Vec3f> positions, std::span<const AvatarAssetDraw> draws);

// The connected part (joined by triangles) of each welded vertex: part[v] is the same number
// for every vertex of one part.
std::vector<int> connectedParts(const Welded& w);

}  // namespace am::render
