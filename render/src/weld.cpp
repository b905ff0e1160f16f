#include "weld.h"

#include <cstring>
#include <unordered_map>

namespace am::render {

Welded weldVertices(std::span<const Vec3f> positions, std::span<const AvatarAssetDraw> draws) {
    struct Key {
        uint32_t x, y, z;
        bool operator==(const Key&) const = default;
    };
    struct Hash {
        size_t operator()(const Key& k) const {
            return (size_t{k.x} * 0x9E3779B1u) ^ (size_t{k.y} * 0x85EBCA77u) ^
                   (size_t{k.z} * 0xC2B2AE3Du);
        }
    };
    auto bits = [](float f) {
        if (f == 0.f) f = 0.f;  // -0 and +0 are one position
        uint32_t u;
        std::memcpy(&u, &f, 4);
        return u;
    };
    Welded w;
    w.weld.resize(positions.size());
    std::unordered_map<Key, int, Hash> seen;
    seen.reserve(positions.size());
    for (size_t v = 0; v < positions.size(); ++v) {
        const Vec3f& p = positions[v];
        const Key k{bits(p.x()), bits(p.y()), bits(p.z())};
        auto [it, added] = seen.try_emplace(k, static_cast<int>(w.positions.size()));
        if (added) w.positions.push_back(p);
        w.weld[v] = it->second;
    }
    for (const AvatarAssetDraw& d : draws)
        for (size_t t = 0; t + 2 < d.indices.size(); t += 3) {
            const uint32_t a = uint32_t(w.weld[d.indices[t]]),
                           b = uint32_t(w.weld[d.indices[t + 1]]),
                           c = uint32_t(w.weld[d.indices[t + 2]]);
            if (a == b || b == c || a == c) continue;
            w.triangles.insert(w.triangles.end(), {a, b, c});
        }
    return w;
}

std::vector<int> connectedParts(const Welded& w) {
    const size_t n = w.positions.size();
    std::vector<int> parent(n);
    for (size_t v = 0; v < n; ++v) parent[v] = static_cast<int>(v);
    auto root = [&](int v) {
        while (parent[size_t(v)] != v) v = parent[size_t(v)] = parent[size_t(parent[size_t(v)])];
        return v;
    };
    for (size_t t = 0; t + 2 < w.triangles.size(); t += 3)
        for (size_t k = 1; k < 3; ++k) {
            const int a = root(int(w.triangles[t])), b = root(int(w.triangles[t + k]));
            if (a != b) parent[size_t(a)] = b;
        }
    std::vector<int> part(n);
    for (size_t v = 0; v < n; ++v) part[v] = root(static_cast<int>(v));
    return part;
}

}  // namespace am::render
