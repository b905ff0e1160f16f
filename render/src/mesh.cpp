#include "render/mesh.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

namespace am::render {

// From mediapipe/python/solutions/face_mesh_connections.py (RIGHT/LEFT are the subject's).
// clang-format off
const std::array<int, 16> kRightEyeLoop = {33,  7,   163, 144, 145, 153, 154, 155,
                                           133, 173, 157, 158, 159, 160, 161, 246};
const std::array<int, 16> kLeftEyeLoop = {263, 249, 390, 373, 374, 380, 381, 382,
                                          362, 398, 384, 385, 386, 387, 388, 466};
const std::array<int, 20> kInnerLipLoop = {78,  95,  88,  178, 87,  14,  317, 402, 318, 324,
                                           308, 415, 310, 311, 312, 13,  82,  81,  80,  191};
const std::array<int, 20> kOuterLipLoop = {61,  146, 91,  181, 84,  17,  314, 405, 321, 375,
                                           291, 409, 270, 269, 267, 0,   37,  39,  40,  185};
// clang-format on
const std::array<int, 10> kRightBrow = {46, 53, 52, 65, 55, 70, 63, 105, 66, 107};
const std::array<int, 10> kLeftBrow = {276, 283, 282, 295, 285, 300, 293, 334, 296, 336};

Result<Mesh> loadObjMesh(const std::string& path) {
    tinyobj::ObjReaderConfig config;
    config.triangulate = false;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, config)) {
        std::string why = reader.Error();
        while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
        std::replace(why.begin(), why.end(), '\n', ' ');
        return fail(path + ": cannot load OBJ: " + (why.empty() ? "unknown error" : why));
    }
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    Mesh mesh;
    const size_t n = attrib.vertices.size() / 3;
    if (n == 0) return fail(path + ": OBJ has no vertices");
    mesh.positions.resize(n);
    for (size_t i = 0; i < n; ++i)
        mesh.positions[i] = objCmToHeadMm(
            {attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]});
    const bool haveUv = !attrib.texcoords.empty();
    if (haveUv) mesh.uvs.assign(n, Vec2f::Zero());
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& faceSizes = shape.mesh.num_face_vertices;
        size_t k = 0;
        for (size_t f = 0; f < faceSizes.size(); ++f) {
            if (faceSizes[f] != 3)
                return fail(path + ": face " + std::to_string(f) + " of shape '" + shape.name +
                            "' has " + std::to_string(faceSizes[f]) + " vertices, need triangles");
            for (int c = 0; c < 3; ++c, ++k) {
                const tinyobj::index_t& idx = shape.mesh.indices[k];
                if (idx.vertex_index < 0 || static_cast<size_t>(idx.vertex_index) >= n)
                    return fail(path + ": face " + std::to_string(f) +
                                ": vertex index out of range");
                mesh.indices.push_back(static_cast<uint32_t>(idx.vertex_index));
                if (haveUv && idx.texcoord_index >= 0 &&
                    static_cast<size_t>(2 * idx.texcoord_index + 1) < attrib.texcoords.size())
                    mesh.uvs[idx.vertex_index] = {attrib.texcoords[2 * idx.texcoord_index],
                                                  attrib.texcoords[2 * idx.texcoord_index + 1]};
            }
        }
    }
    if (mesh.indices.empty()) return fail(path + ": OBJ has no faces");
    return mesh;
}

void computeNormals(std::span<const Vec3f> positions, std::span<const uint32_t> indices,
                    std::span<Vec3f> normals) {
    for (Vec3f& n : normals) n.setZero();
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        const uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
        const Vec3f n = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        normals[a] += n;
        normals[b] += n;
        normals[c] += n;
    }
    for (Vec3f& n : normals) {
        const float len = n.norm();
        n = len > 0 ? Vec3f(n / len) : Vec3f(0, 0, -1);
    }
}

int removeTrianglesInside(Mesh& mesh, std::span<const int> loop) {
    auto inLoop = [&](uint32_t v) {
        return std::find(loop.begin(), loop.end(), static_cast<int>(v)) != loop.end();
    };
    std::vector<uint32_t> kept;
    kept.reserve(mesh.indices.size());
    int removed = 0;
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        if (inLoop(mesh.indices[t]) && inLoop(mesh.indices[t + 1]) && inLoop(mesh.indices[t + 2])) {
            ++removed;
            continue;
        }
        kept.insert(kept.end(), mesh.indices.begin() + t, mesh.indices.begin() + t + 3);
    }
    mesh.indices = std::move(kept);
    return removed;
}

void openEyesAndMouth(Mesh& mesh) {
    removeTrianglesInside(mesh, kRightEyeLoop);
    removeTrianglesInside(mesh, kLeftEyeLoop);
    removeTrianglesInside(mesh, kInnerLipLoop);
    // kInnerLipLoop runs from corner 78 along the lower lip (1..9) to corner 308 (10) and
    // back along the upper lip (11..19): lower k pairs with upper 20 - k.
    for (int k = 1; k <= 9; ++k) {
        Vec3f& lower = mesh.positions[kInnerLipLoop[k]];
        Vec3f& upper = mesh.positions[kInnerLipLoop[20 - k]];
        const Vec3f mid = 0.5f * (lower + upper);
        lower = mid + Vec3f(0, 0.15f, 0);
        upper = mid - Vec3f(0, 0.15f, 0);
    }
}

std::vector<std::array<int, 2>> uniqueEdges(std::span<const uint32_t> indices) {
    std::vector<std::array<int, 2>> edges;
    for (size_t t = 0; t + 2 < indices.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            int a = static_cast<int>(indices[t + k]),
                b = static_cast<int>(indices[t + (k + 1) % 3]);
            if (a > b) std::swap(a, b);
            edges.push_back({a, b});
        }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    return edges;
}

std::vector<std::array<int, 2>> boundaryEdges(std::span<const uint32_t> indices) {
    std::map<std::array<int, 2>, int> count;
    for (size_t t = 0; t + 2 < indices.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            int a = static_cast<int>(indices[t + k]),
                b = static_cast<int>(indices[t + (k + 1) % 3]);
            ++count[{std::min(a, b), std::max(a, b)}];
        }
    std::vector<std::array<int, 2>> out;
    for (size_t t = 0; t + 2 < indices.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            const int a = static_cast<int>(indices[t + k]);
            const int b = static_cast<int>(indices[t + (k + 1) % 3]);
            if (count[{std::min(a, b), std::max(a, b)}] == 1) out.push_back({a, b});
        }
    return out;
}

Result<FeatureMap> loadFeatureMap(const std::string& path, int vertexCount) {
    std::ifstream in(path);
    if (!in) return fail(path + ": cannot open feature map");
    FeatureMap map;
    std::array<bool, kFeatureCount> seen{};
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#' || line == "name,vertex") continue;
        const auto comma = line.find(',');
        const std::string where = path + ":" + std::to_string(lineNo) + ": ";
        if (comma == std::string::npos) return fail(where + "expected name,vertex");
        const std::string name = line.substr(0, comma);
        const auto feature = featureFromName(name);
        if (!feature) return fail(where + "unknown feature '" + name + "'");
        int vertex = -1;
        std::istringstream num(line.substr(comma + 1));
        if (!(num >> vertex) || vertex < 0 || vertex >= vertexCount)
            return fail(where + "vertex of '" + name + "' is not an index below " +
                        std::to_string(vertexCount));
        const int f = static_cast<int>(*feature);
        if (seen[f]) return fail(where + "feature '" + name + "' given twice");
        seen[f] = true;
        map.vertex[f] = vertex;
    }
    for (int f = 0; f < kFeatureCount; ++f)
        if (!seen[f])
            return fail(path + ": feature '" + std::string(kFeatureNames[f]) + "' missing");
    return map;
}

}  // namespace am::render
