// Triangle meshes in the head frame, the OBJ loader, normals and the feature-vertex map.
//
// Axes. Everything in render is in the head frame of METHOD.md section 0: millimetres,
// x to image right (the subject's LEFT when facing the camera), y down, z forward (away
// from the camera). The MediaPipe OBJ is in centimetres with +y up, +z toward the camera
// and +x the subject's left, so p_head = 10 * (x, -y, -z): a 180 degree turn about x, which
// keeps triangle winding (counter-clockwise seen from outside) and outward normals.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/result.h"

namespace am::render {

using Vec3f = Eigen::Vector3f;
using Vec2f = Eigen::Vector2f;

// The OBJ's (cm, +y up, +z toward the camera) to the head frame (mm, y down, z forward).
inline Vec3f objCmToHeadMm(const Vec3f& p) {
    return {10.f * p.x(), -10.f * p.y(), -10.f * p.z()};
}

struct Mesh {
    std::vector<Vec3f> positions;   // head frame, mm
    std::vector<Vec2f> uvs;         // one per vertex (empty when the file has none)
    std::vector<uint32_t> indices;  // triangles, counter-clockwise seen from outside

    int vertexCount() const { return static_cast<int>(positions.size()); }
    int triangleCount() const { return static_cast<int>(indices.size() / 3); }
};

// Loads a triangle OBJ (tinyobjloader) into one vertex per `v` line (so vertex i of the
// file is vertex i of the mesh, as the MediaPipe landmark indices need), converted with
// objCmToHeadMm(). Fails on a missing file, a parse error or a non-triangle face.
Result<Mesh> loadObjMesh(const std::string& path);

// Area-weighted vertex normals (unit, outward) of the triangles `indices` over `positions`.
// Vertices that no triangle uses get (0, 0, -1). No allocation.
void computeNormals(std::span<const Vec3f> positions, std::span<const uint32_t> indices,
                    std::span<Vec3f> normals);

// Removes the triangles whose three vertices all belong to `loop` (a closed contour such as
// an eye rim or the inner lips), opening the hole the contour bounds. Returns how many.
int removeTrianglesInside(Mesh& mesh, std::span<const int> loop);

// The MediaPipe face made drawable with moving lids and lips: removes the triangles that
// close the eye openings and the mouth slit, and shuts the lips at rest (the canonical face
// rests with them 5 mm apart: each upper inner-lip vertex and its lower partner meet
// half-way, 0.3 mm apart), so that the neutral mouth is closed and lip_bottom moving down
// opens it.
void openEyesAndMouth(Mesh& mesh);

// Each undirected edge once, as (a, b) with a < b.
std::vector<std::array<int, 2>> uniqueEdges(std::span<const uint32_t> indices);

// Edges used by one triangle only, as (a, b) in the triangle's winding order.
std::vector<std::array<int, 2>> boundaryEdges(std::span<const uint32_t> indices);

// The control vertex of each feature point (core/features.h order).
struct FeatureMap {
    std::array<int, kFeatureCount> vertex{};
};

// Reads `name,vertex` lines (header line and `#` comments allowed); every feature must
// appear exactly once with an index below vertexCount.
Result<FeatureMap> loadFeatureMap(const std::string& path, int vertexCount);

// Contours of the MediaPipe face mesh (landmark indices), used to open the eyes and mouth
// and to colour lips and brows.
extern const std::array<int, 16> kRightEyeLoop;
extern const std::array<int, 16> kLeftEyeLoop;
extern const std::array<int, 20> kInnerLipLoop;
extern const std::array<int, 20> kOuterLipLoop;
extern const std::array<int, 10> kRightBrow;
extern const std::array<int, 10> kLeftBrow;

}  // namespace am::render
