// glTF 2.0 models (.glb and .gltf) as triangle lists with their materials and base-colour
// textures, for avatars a venue brings.
//
// Parsed by tinygltf (Debian's libtinygltf-dev), then checked here: tinygltf does not
// check accessor, index or node ranges, so every one is checked before it is read. Bad
// input gives one line naming the file and the reason; nothing throws out of these calls.
//
// Frame: positions and normals are in the file's scene frame (glTF: metres, +y up, +z
// toward the viewer), each node's transform applied (world space); no head-frame
// conversion is made here.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/result.h"

namespace am::render {

// Sizes refused before anything that large is allocated or decoded.
constexpr int kGltfMaxVertices = 1 << 20;                 // over all primitives
constexpr int kGltfMaxIndices = 3 * kGltfMaxVertices;     // over all primitives
constexpr size_t kGltfMaxBufferBytes = size_t{16} << 20;  // each buffer and each image file
constexpr size_t kGltfMaxFileBytes = size_t{64} << 20;    // the .glb or .gltf itself
constexpr int kGltfMaxTextureSide = 4096;
constexpr size_t kGltfMaxTextureBytes = size_t{64} << 20;  // all decoded RGBA textures

// A decoded base-colour texture: width * height RGBA8 pixels, rows top first.
struct GltfTexture {
    std::string name;  // the glTF image's name
    int width = 0;
    int height = 0;
    std::vector<uint8_t> rgba;
};

struct GltfMaterial {
    std::string name;
    Eigen::Vector4f baseColorFactor{1.f, 1.f, 1.f, 1.f};  // linear RGBA
    int baseColorTexture = -1;                            // into GltfModel::textures, or -1
    // The material's "extras": {"look": NAME}, the [avatar.look] colour that tints it
    // (avatar_asset.h), or empty.
    std::string look;
};

// One triangle list with one material (skin, eyes, teeth and hair are separate ones).
struct GltfPrimitive {
    std::string meshName;
    std::string nodeName;                                 // the node that places this mesh
    int material = 0;                                     // into GltfModel::materials
    Eigen::Matrix4f world = Eigen::Matrix4f::Identity();  // the node's world transform
    std::vector<Eigen::Vector3f> positions;               // world space
    std::vector<Eigen::Vector3f> normals;  // world space, unit; computed when the file has none
    std::vector<Eigen::Vector2f> uvs;      // TEXCOORD_0, (0,0) top left; empty when absent
    std::vector<uint32_t> indices;         // triangles, counter-clockwise seen from outside

    int vertexCount() const { return static_cast<int>(positions.size()); }
    int triangleCount() const { return static_cast<int>(indices.size() / 3); }
};

// A node of the default scene: its name and the origin of its world transform (a marker
// node, e.g. one named after a feature point, places a point this way).
struct GltfNode {
    std::string name;
    Eigen::Vector3f position = Eigen::Vector3f::Zero();  // world space
};

struct GltfModel {
    // One entry per drawn (node, primitive) pair of the default scene, in node order.
    std::vector<GltfPrimitive> primitives;
    // The file's materials in file order; a primitive with none gets glTF's default
    // material (white, untextured, named "default"), appended last.
    std::vector<GltfMaterial> materials;
    std::vector<GltfTexture> textures;
    std::vector<GltfNode> nodes;  // every node of the default scene, depth-first

    int vertexCount() const;
    int triangleCount() const;
};

// Loads a .glb (binary, magic "glTF") or a .gltf (JSON); the kind is told by the content.
// Buffers and images may be in the GLB's BIN chunk, in data: URIs or in files inside the
// model's folder; any other URI (another folder, a network scheme) is refused.
Result<GltfModel> loadGltf(const std::string& path);

// The same from bytes in memory. `name` stands for the file in messages; relative URIs are
// resolved inside `baseDir`, and refused when it is empty.
Result<GltfModel> loadGltfFromMemory(std::span<const uint8_t> bytes, const std::string& name,
                                     const std::string& baseDir = "");

}  // namespace am::render
