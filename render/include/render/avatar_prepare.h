// Preparing a glTF head as an avatar (`avatar-tool prepare-avatar`): the feature
// vertices, the eye and mouth openings, the K-means regions (kmeans.h) and the RBF weights W
// (rbf.h) of METHOD.md section 5, packed as an AvatarAsset.
//
// Vertex numbering: the model's primitives' vertices one after another, in
// GltfModel::primitives order. Feature indices (JSON or found from nodes) count in it, and
// the asset keeps it.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/result.h"
#include "render/avatar_asset.h"
#include "render/gltf_model.h"
#include "render/rbf.h"

namespace am::render {

// glTF's frame (metres, +y up, +z toward the viewer) to the head frame (mm, y down, z
// forward): a half turn about x, which keeps the winding, and a scale.
inline Vec3f gltfToHeadMm(const Eigen::Vector3f& p) {
    return {1000.f * p.x(), -1000.f * p.y(), -1000.f * p.z()};
}

// Features from marker nodes: the node named after each feature (core/features.h names)
// places it, and its control vertex is the model's vertex nearest to the node's origin.
// `name` stands for the file in the message, which names the first missing feature.
Result<FeatureMap> featuresFromNodes(const GltfModel& model, const std::string& name);

// Features from JSON `{"points": {"r_eye_outer": 12, ...}}` (vertex indices, numbering
// above): each of the 17 present (a repeated key: the last counts, as JSON parsers do),
// an integer below vertexCount. The error names `name`
// and the key.
Result<FeatureMap> parseFeatureJson(std::string_view text, const std::string& name,
                                    int vertexCount);
Result<FeatureMap> loadFeatureJson(const std::string& path, int vertexCount);

// Marker nodes that frame the view, optional: the point the view centres on and the one the
// head turns about. Without them: the middle of the model's box, and the middle of the box's
// lowest edge.
inline constexpr std::string_view kLookCentreNode = "look_centre";
inline constexpr std::string_view kPivotNode = "pivot";

struct PrepareOptions {
    RbfParams rbf;  // its sigmaWeight is replaced by each of sigmaWeights in turn
    // Tried in order until one builds within rbf.maxAmplification: a model's feature layout
    // decides which conditions its kernel matrices well enough (a brow far from its eye's
    // four points overshoots at 0.5 on some heads; smaller weights spread motion less).
    std::vector<float> sigmaWeights = {0.5f, 0.4f, 0.3f};
    // See avatarRegions(); tried again 10 and 100 times heavier while a control vertex falls
    // outside its feature's region.
    float regionControlWeight = 100.f;
};

// What preparing found, for the tool's summary.
struct PrepareReport {
    int weldedVertices = 0;  // distinct positions the regions and the RBF are built over
    // Boundary edges around each opening (right eye, left eye, mouth): 0 means the mesh is
    // closed there, so the lids or lips stretch as one sheet instead of parting.
    std::array<int, 3> openingEdges{};
    float eyeDistanceMm = 0;  // between the eye centres (retarget.h), about 63 on a life-size head
    float sigmaWeight = 0;    // the one that built
    float rbfResidual = 0;
    float amplification = 0;
};

// The model's vertices (head frame), draws, materials and textures as an asset, without
// feature points, regions or weights: what prepareAvatar() starts from, and what the
// frontal picture of the landmark way of finding the features is drawn from
// (avatar_frontal.h).
Result<AvatarAsset> avatarMesh(const GltfModel& model);

// Builds the asset. Vertices of all primitives that share a position are welded for the
// regions and the distances along the mesh (glTF splits vertices at UV and normal seams),
// and each gets its welded vertex's region and row of W.
Result<AvatarAsset> prepareAvatar(const GltfModel& model, const FeatureMap& features,
                                  const PrepareOptions& options = {},
                                  PrepareReport* report = nullptr);

// A frontal orthographic picture of the rest mesh (software z-buffer, no GL): each region in
// its own colour, shaded by the normal, the opening edges in white and the feature points as
// yellow crosses.
RgbImage drawRegions(const AvatarAsset& asset, int width, int height);

}  // namespace am::render
