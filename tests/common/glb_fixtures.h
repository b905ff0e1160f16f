// Small glTF 2.0 files written by the tests (the glTF loader's tests and its fuzz seeds),
// with the tools' writer: a JSON document the test can edit before writing, and one binary
// buffer.
#pragma once

#include <stb_image_write.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "glb_writer.h"

namespace am::test {

// PNG bytes of width x height RGBA pixels (stb_image_write, as core/image_io does).
inline std::string encodePng(int width, int height, const std::vector<uint8_t>& rgba) {
    std::string png;
    auto append = [](void* context, void* data, int size) {
        static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                                   static_cast<size_t>(size));
    };
    stbi_write_png_to_func(append, &png, width, height, 4, rgba.data(), width * 4);
    return png;
}

// The project's .glb writer (tools/builtin/glb_writer.h).
using GlbWriter = tool::GlbWriter;

// The 2x2 base-colour texture of avatarGlb(): red, green / blue, half-transparent white.
inline const std::vector<uint8_t>& avatarTexturePixels() {
    static const std::vector<uint8_t> pixels = {255, 0, 0,   255, 0,   255, 0,   255,
                                                0,   0, 255, 255, 255, 255, 255, 128};
    return pixels;
}

// Materials 0 "skin" (factor (1, 0.8, 0.7, 1), texture 0) and 1 "eyes" (factor (0.1, 0.2,
// 0.3, 1), untextured).
inline nlohmann::json skinAndEyesMaterials() {
    return {
        {{"name", "skin"},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", {1.0, 0.8, 0.7, 1.0}}, {"baseColorTexture", {{"index", 0}}}}}},
        {{"name", "eyes"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.1, 0.2, 0.3, 1.0}}}}}};
}

// A small avatar: node "root" (translation (0, 1.5, 0), scale 2) holds node "head" (turned
// 90 degrees about +y) with mesh "head" of two primitives: "skin", a textured unit quad
// in z = 0 facing +z (indexed, unsigned short), and "teeth", one triangle with no material;
// and node "eye_l" (matrix: translation (0.03, 0, 0.1)) with mesh "eye": one non-indexed
// triangle of material "eyes". Materials: 0 "skin" (factor (1, 0.8, 0.7, 1), the 2x2 PNG in
// a bufferView), 1 "eyes" (factor (0.1, 0.2, 0.3, 1), untextured).
inline GlbWriter avatarGlb() {
    GlbWriter w;
    const std::vector<float> quad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const std::vector<float> quadNormals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    const std::vector<float> quadUvs = {0, 1, 1, 1, 1, 0, 0, 0};
    const std::vector<uint16_t> quadIndices = {0, 1, 2, 0, 2, 3};
    const std::vector<float> tri = {0, 0, 0, 0.01f, 0, 0, 0, 0.01f, 0};
    const std::vector<uint8_t> triIndices = {0, 1, 2};
    const int pos = w.addAccessor(quad, 5126, "VEC3", 4);
    const int nrm = w.addAccessor(quadNormals, 5126, "VEC3", 4);
    const int uv = w.addAccessor(quadUvs, 5126, "VEC2", 4);
    const int idx = w.addAccessor(quadIndices, 5123, "SCALAR", 6);
    const int triPos = w.addAccessor(tri, 5126, "VEC3", 3);
    const int triIdx = w.addAccessor(triIndices, 5121, "SCALAR", 3);
    const int eyePos = w.addAccessor(tri, 5126, "VEC3", 3);
    const std::string png = encodePng(2, 2, avatarTexturePixels());
    const int image = w.addView(png.data(), png.size());
    w.json["images"] = {
        {{"name", "skin_albedo"}, {"bufferView", image}, {"mimeType", "image/png"}}};
    w.json["textures"] = {{{"source", 0}}};
    w.json["materials"] = skinAndEyesMaterials();
    w.json["meshes"] = {
        {{"name", "head"},
         {"primitives",
          {{{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}}},
            {"indices", idx},
            {"material", 0}},
           {{"attributes", {{"POSITION", triPos}}}, {"indices", triIdx}}}}},
        {{"name", "eye"},
         {"primitives", {{{"attributes", {{"POSITION", eyePos}}}, {"material", 1}, {"mode", 4}}}}}};
    const double s = std::sqrt(0.5);
    w.json["nodes"] = {{{"name", "root"},
                        {"translation", {0, 1.5, 0}},
                        {"scale", {2, 2, 2}},
                        {"children", {1, 2}}},
                       {{"name", "head"}, {"mesh", 0}, {"rotation", {0, s, 0, s}}},
                       {{"name", "eye_l"},
                        {"mesh", 1},
                        {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.03, 0, 0.1, 1}}}};
    w.json["scenes"] = {{{"nodes", {0}}}};
    w.json["scene"] = 0;
    return w;
}

// The smallest drawable file: one non-indexed triangle in one node, no material.
inline GlbWriter triangleGlb() {
    GlbWriter w;
    const std::vector<float> tri = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const int pos = w.addAccessor(tri, 5126, "VEC3", 3);
    w.json["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}}};
    w.json["nodes"] = {{{"mesh", 0}}};
    return w;
}

}  // namespace am::test
