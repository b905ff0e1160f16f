// A prepared avatar: a glTF head with its feature vertices, K-means regions and
// RBF weights W (METHOD.md section 5) computed once by `avatar-tool prepare-avatar`, stored
// so the firmware loads it with no parsing, no image decoding and no solve.
//
// File layout (docs/avatars.md), little-endian:
//   header (16 bytes): magic "AMAV", u32 version (kAvatarAssetVersion), u32 payload bytes,
//                      u32 CRC-32 (IEEE, as zlib) of the payload
//   payload: u32 vertices, draws, materials, textures; 17 x u32 feature vertices;
//            2 x f32 rest eye openings (right, left);
//            3 x f32 look centre, 3 x f32 pivot (the framing, head frame);
//            per texture: u32 width, height, width * height * 4 bytes RGBA (rows top first);
//            per material: 4 x f32 base colour, i32 texture (-1: none), u32 look colour
//                          (AvatarLookColour);
//            per draw: u32 material, u32 index count, the u32 indices (into all vertices);
//            per vertex: 3 x f32 position, 3 x f32 normal, 2 x f32 uv, u8 region;
//            then W, vertices x 17 f32, row-major.
// Positions are in the head frame (render/mesh.h: mm, x right, y down, z forward).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/result.h"
#include "render/mesh.h"
#include "render/rbf.h"

namespace am::render {

inline constexpr uint32_t kAvatarAssetVersion = 2;
inline constexpr size_t kAvatarAssetHeaderBytes = 16;
// Counts refused by the reader before anything that large is allocated.
inline constexpr uint32_t kAvatarAssetMaxVertices = 1u << 20;
inline constexpr uint32_t kAvatarAssetMaxIndices = 3u << 20;  // over all draws
inline constexpr uint32_t kAvatarAssetMaxMaterials = 64;
inline constexpr uint32_t kAvatarAssetMaxTextures = 16;
inline constexpr uint32_t kAvatarAssetMaxTextureSide = 4096;
inline constexpr size_t kAvatarAssetMaxBytes = size_t{256} << 20;

struct AvatarAssetTexture {
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> rgba;  // width * height * 4, rows top first
};

// The [avatar.look] colour (render/avatar.h AvatarLook) that tints a material: its base colour
// is authored for the default look, and a configured colour scales it by the ratio of the two
// (linear, per channel). From the glTF material's extras {"look": "skin"} (or "hair", "eyes",
// "lips").
enum class AvatarLookColour : uint32_t { None, Skin, Hair, Eyes, Lips };
inline constexpr uint32_t kAvatarLookColours = 5;

struct AvatarAssetMaterial {
    Eigen::Vector4f baseColor{1.f, 1.f, 1.f, 1.f};  // linear RGBA
    int32_t texture = -1;                           // into textures, or -1
    AvatarLookColour look = AvatarLookColour::None;
};

// The triangles of one material: one draw call.
struct AvatarAssetDraw {
    uint32_t material = 0;
    std::vector<uint32_t> indices;  // into the asset's vertices
};

struct AvatarAsset {
    std::vector<Vec3f> positions;  // head frame, mm (the rest mesh)
    std::vector<Vec3f> normals;    // unit
    std::vector<Vec2f> uvs;        // (0, 0) top left; (0, 0) where the model has none
    std::vector<uint8_t> regions;  // K-means region (kFeatureGroup index) of each vertex
    std::vector<AvatarAssetDraw> draws;
    std::vector<AvatarAssetMaterial> materials;
    std::vector<AvatarAssetTexture> textures;
    FeatureMap features;
    std::array<float, 2> eyeOpeningMm{};  // rest distance of each eye's lids (right, left)
    // Framing: the view centres on lookCentre; the head turns about pivot (the top of the neck).
    Vec3f lookCentre = Vec3f::Zero();
    Vec3f pivot = Vec3f::Zero();
    RbfDeformer::Weights weights;  // W: vertices x kFeatureCount

    int vertexCount() const { return static_cast<int>(positions.size()); }
};

// The file's bytes. The asset must be consistent (the reader's checks); it is not checked here.
std::vector<uint8_t> serializeAvatarAsset(const AvatarAsset& asset);
Status writeAvatarAsset(const std::string& path, const AvatarAsset& asset);

// Parses bytes; `name` stands for the file in the one-line error ("NAME: reason"): wrong
// magic, other version, truncated or trailing bytes, checksum, a count beyond the limits
// above, an index out of range, a value that is not finite.
Result<AvatarAsset> parseAvatarAsset(std::span<const uint8_t> bytes, const std::string& name);
Result<AvatarAsset> loadAvatarAsset(const std::string& path);

}  // namespace am::render
