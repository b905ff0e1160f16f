// A generated head for the avatar-preparation tests and benches (issue 20): the front of an
// ellipsoid as a grid of `stepMm` (glTF metres, +y up, face toward +z), with the eye and
// mouth openings cut out, the 17 feature points as marker nodes named after them, and
// three primitives: the face's left and right halves (material "skin", textured, sharing
// the x = 0 column as duplicated vertices, as a UV seam splits them) and one eye plate
// behind both eyes (material "eyes").
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/features.h"
#include "glb_fixtures.h"

namespace am::test {

// Feature points in mm, glTF axes (x = the subject's left, y up), on the face's grid plane
// before the ellipsoid lifts them (core/features.h order).
inline const std::array<std::array<float, 2>, kFeatureCount>& headFeaturePointsMm() {
    static const std::array<std::array<float, 2>, kFeatureCount> p = {{
        {-45, 20},
        {-15, 20},
        {-30, 25},
        {-30, 15},  // r_eye outer inner top bottom
        {45, 20},
        {15, 20},
        {30, 25},
        {30, 15},  // l_eye
        {-50, 45},
        {-15, 45},
        {50, 45},
        {15, 45},  // brows
        {-25, -45},
        {25, -45},
        {0, -40},
        {0, -50},  // mouth right left, lip top bottom
        {0, 0},    // nose tip
    }};
    return p;
}

// The surface height (mm, toward the viewer) of the head at (x, y) mm.
inline float headZMm(float x, float y) {
    const float rx = 80, ry = 100, rz = 90;
    const float q = 1 - (x / rx) * (x / rx) - (y / ry) * (y / ry);
    const float nose = 12.f * std::exp(-(x * x + y * y) / 150.f);
    return rz * std::sqrt(std::max(q, 0.05f)) + nose;
}

// Inside an opening: the eyes (ellipses 15 x 5 mm about (+-30, 20)) and the mouth (25 x 5 mm
// about (0, -45)).
inline bool inHeadOpening(float x, float y) {
    auto in = [&](float cx, float cy, float ax, float ay) {
        const float u = (x - cx) / ax, v = (y - cy) / ay;
        return u * u + v * v < 1;
    };
    return in(-30, 20, 15, 5) || in(30, 20, 15, 5) || in(0, -45, 25, 5);
}

inline GlbWriter headGlb(float stepMm = 5.f) {
    GlbWriter w;
    const float x0 = -70, x1 = 70, y0 = -90, y1 = 70;
    const int nx = int(std::lround((x1 - x0) / stepMm)) + 1;
    const int ny = int(std::lround((y1 - y0) / stepMm)) + 1;
    const int mid = nx / 2;  // the column the halves share
    std::vector<nlohmann::json> primitives;
    for (int half = 0; half < 2; ++half) {
        const int c0 = half == 0 ? 0 : mid, c1 = half == 0 ? mid : nx - 1;
        std::vector<float> pos, uv;
        std::vector<uint32_t> idx;
        const int cols = c1 - c0 + 1;
        for (int j = 0; j < ny; ++j)
            for (int i = c0; i <= c1; ++i) {
                const float x = x0 + (x1 - x0) * float(i) / float(nx - 1);
                const float y = y0 + (y1 - y0) * float(j) / float(ny - 1);
                pos.insert(pos.end(), {x / 1000, y / 1000, headZMm(x, y) / 1000});
                uv.insert(uv.end(), {float(i) / float(nx - 1), 1 - float(j) / float(ny - 1)});
            }
        for (int j = 0; j + 1 < ny; ++j)
            for (int i = 0; i + 1 < cols; ++i) {
                const float cx = x0 + (x1 - x0) * (float(c0 + i) + 0.5f) / float(nx - 1);
                const float cy = y0 + (y1 - y0) * (float(j) + 0.5f) / float(ny - 1);
                if (inHeadOpening(cx, cy)) continue;
                const uint32_t a = uint32_t(j * cols + i), b = a + 1, c = a + uint32_t(cols) + 1,
                               d = a + uint32_t(cols);
                idx.insert(idx.end(), {a, b, c, a, c, d});  // counter-clockwise seen from +z
            }
        const size_t n = pos.size() / 3;
        const int p = w.addAccessor(pos, 5126, "VEC3", n);
        const int t = w.addAccessor(uv, 5126, "VEC2", n);
        const int i = w.addAccessor(idx, 5125, "SCALAR", idx.size());
        primitives.push_back({{"attributes", {{"POSITION", p}, {"TEXCOORD_0", t}}},
                              {"indices", i},
                              {"material", 0}});
    }
    // The eye plate: a quad 10 mm behind the face across both eyes.
    const std::vector<float> plate = {-0.05f, 0.01f, 0.07f, 0.05f,  0.01f, 0.07f,
                                      0.05f,  0.03f, 0.07f, -0.05f, 0.03f, 0.07f};
    const std::vector<uint16_t> plateIdx = {0, 1, 2, 0, 2, 3};
    const int pp = w.addAccessor(plate, 5126, "VEC3", 4);
    const int pi = w.addAccessor(plateIdx, 5123, "SCALAR", 6);
    primitives.push_back({{"attributes", {{"POSITION", pp}}}, {"indices", pi}, {"material", 1}});

    const std::string png = encodePng(2, 2, avatarTexturePixels());
    const int image = w.addView(png.data(), png.size());
    w.json["images"] = {{{"name", "skin"}, {"bufferView", image}, {"mimeType", "image/png"}}};
    w.json["textures"] = {{{"source", 0}}};
    w.json["materials"] = skinAndEyesMaterials();
    w.json["meshes"] = {{{"name", "head"}, {"primitives", primitives}}};
    nlohmann::json nodes = {{{"name", "head"}, {"mesh", 0}}};
    nlohmann::json roots = {0};
    for (int f = 0; f < kFeatureCount; ++f) {
        const auto& q = headFeaturePointsMm()[size_t(f)];
        nodes.push_back({{"name", std::string(kFeatureNames[size_t(f)])},
                         {"translation", {q[0] / 1000, q[1] / 1000, headZMm(q[0], q[1]) / 1000}}});
        roots.push_back(f + 1);
    }
    w.json["nodes"] = nodes;
    w.json["scenes"] = {{{"nodes", roots}}};
    w.json["scene"] = 0;
    return w;
}

}  // namespace am::test
