#include "render/avatar_asset.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "core/crc32.h"
#include "core/input_file.h"

namespace am::render {
namespace {

constexpr char kMagic[4] = {'A', 'M', 'A', 'V'};

class Writer {
public:
    std::vector<uint8_t> bytes;
    void u32(uint32_t v) {
        for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<uint8_t>(v >> (8 * i)));
    }
    void f32(float v) {
        uint32_t u;
        std::memcpy(&u, &v, 4);
        u32(u);
    }
    void raw(const uint8_t* p, size_t n) { bytes.insert(bytes.end(), p, p + n); }
};

// Bounds-checked reads from the payload; the first failure sticks.
class Reader {
public:
    explicit Reader(std::span<const uint8_t> b) : b_(b) {}
    bool has(size_t n) const { return ok_ && b_.size() - at_ >= n; }
    uint32_t u32() {
        if (!need(4)) return 0;
        uint32_t v = 0;
        for (int i = 0; i < 4; ++i) v |= uint32_t{b_[at_ + size_t(i)]} << (8 * i);
        at_ += 4;
        return v;
    }
    float f32() {
        const uint32_t u = u32();
        float v;
        std::memcpy(&v, &u, 4);
        return v;
    }
    uint8_t u8() {
        if (!need(1)) return 0;
        return b_[at_++];
    }
    void raw(uint8_t* out, size_t n) {
        if (!need(n)) return;
        std::memcpy(out, b_.data() + at_, n);
        at_ += n;
    }
    bool ok() const { return ok_; }
    size_t left() const { return b_.size() - at_; }

private:
    bool need(size_t n) {
        if (!has(n)) ok_ = false;
        return ok_;
    }
    std::span<const uint8_t> b_;
    size_t at_ = 0;
    bool ok_ = true;
};

uint32_t readLe32(const uint8_t* p) {
    return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}

std::string str(uint64_t v) {
    return std::to_string(v);
}

Result<AvatarAsset> parsePayload(Reader& r) {
    const std::string truncated = "truncated payload";
    AvatarAsset a;
    const uint32_t nv = r.u32(), nd = r.u32(), nm = r.u32(), nt = r.u32();
    if (!r.ok()) return fail(truncated);
    if (nv == 0 || nv > kAvatarAssetMaxVertices)
        return fail(str(nv) + " vertices (1 .. " + str(kAvatarAssetMaxVertices) + ")");
    if (nd > kAvatarAssetMaxMaterials)
        return fail(str(nd) + " draws (at most " + str(kAvatarAssetMaxMaterials) + ")");
    if (nm == 0 || nm > kAvatarAssetMaxMaterials)
        return fail(str(nm) + " materials (1 .. " + str(kAvatarAssetMaxMaterials) + ")");
    if (nt > kAvatarAssetMaxTextures)
        return fail(str(nt) + " textures (at most " + str(kAvatarAssetMaxTextures) + ")");
    for (int f = 0; f < kFeatureCount; ++f) {
        const uint32_t v = r.u32();
        if (r.ok() && v >= nv)
            return fail(std::string("feature ") + std::string(kFeatureNames[size_t(f)]) +
                        " is vertex " + str(v) + ", beyond the " + str(nv) + " vertices");
        a.features.vertex[size_t(f)] = static_cast<int>(v);
    }
    for (float& e : a.eyeOpeningMm) {
        e = r.f32();
        if (r.ok() && !(std::isfinite(e) && e >= 0)) return fail("an eye opening is not finite");
    }
    for (Vec3f* p : {&a.lookCentre, &a.pivot})
        for (int k = 0; k < 3; ++k) {
            (*p)[k] = r.f32();
            if (r.ok() && !std::isfinite((*p)[k])) return fail("the framing is not finite");
        }
    if (!r.ok()) return fail(truncated);

    a.textures.resize(nt);
    for (uint32_t t = 0; t < nt; ++t) {
        AvatarAssetTexture& tex = a.textures[t];
        tex.width = r.u32();
        tex.height = r.u32();
        if (!r.ok()) return fail(truncated);
        if (tex.width == 0 || tex.height == 0 || tex.width > kAvatarAssetMaxTextureSide ||
            tex.height > kAvatarAssetMaxTextureSide)
            return fail("texture " + str(t) + " is " + str(tex.width) + "x" + str(tex.height) +
                        " (sides 1 .. " + str(kAvatarAssetMaxTextureSide) + ")");
        const size_t bytes = size_t{tex.width} * tex.height * 4;
        if (!r.has(bytes)) return fail(truncated);
        tex.rgba.resize(bytes);
        r.raw(tex.rgba.data(), bytes);
    }
    a.materials.resize(nm);
    for (uint32_t m = 0; m < nm; ++m) {
        AvatarAssetMaterial& mat = a.materials[m];
        for (int k = 0; k < 4; ++k) mat.baseColor[k] = r.f32();
        mat.texture = static_cast<int32_t>(r.u32());
        const uint32_t look = r.u32();
        if (!r.ok()) return fail(truncated);
        if (look >= kAvatarLookColours)
            return fail("material " + str(m) + ": look colour " + str(look) + " (0 .. " +
                        str(kAvatarLookColours - 1) + ")");
        mat.look = static_cast<AvatarLookColour>(look);
        if (!mat.baseColor.allFinite()) return fail("material " + str(m) + ": colour not finite");
        if (mat.texture < -1 || mat.texture >= static_cast<int32_t>(nt))
            return fail("material " + str(m) + " names texture " + std::to_string(mat.texture) +
                        " of " + str(nt));
    }
    uint64_t totalIndices = 0;
    a.draws.resize(nd);
    for (uint32_t d = 0; d < nd; ++d) {
        AvatarAssetDraw& draw = a.draws[d];
        draw.material = r.u32();
        const uint32_t ni = r.u32();
        if (!r.ok()) return fail(truncated);
        if (draw.material >= nm)
            return fail("draw " + str(d) + " names material " + str(draw.material) + " of " +
                        str(nm));
        totalIndices += ni;
        if (totalIndices > kAvatarAssetMaxIndices)
            return fail("more than " + str(kAvatarAssetMaxIndices) + " indices");
        if (ni % 3) return fail("draw " + str(d) + ": " + str(ni) + " indices, not triangles");
        if (!r.has(size_t{ni} * 4)) return fail(truncated);
        draw.indices.resize(ni);
        for (uint32_t& i : draw.indices) {
            i = r.u32();
            if (i >= nv)
                return fail("draw " + str(d) + ": index " + str(i) + " beyond the " + str(nv) +
                            " vertices");
        }
    }
    if (!r.has(size_t{nv} * (8 * 4 + 1 + kFeatureCount * 4))) return fail(truncated);
    a.positions.resize(nv);
    a.normals.resize(nv);
    a.uvs.resize(nv);
    a.regions.resize(nv);
    for (uint32_t v = 0; v < nv; ++v) {
        for (int k = 0; k < 3; ++k) a.positions[v][k] = r.f32();
        for (int k = 0; k < 3; ++k) a.normals[v][k] = r.f32();
        for (int k = 0; k < 2; ++k) a.uvs[v][k] = r.f32();
        a.regions[v] = r.u8();
        if (!a.positions[v].allFinite() || !a.normals[v].allFinite() || !a.uvs[v].allFinite())
            return fail("vertex " + str(v) + " is not finite");
        if (a.regions[v] >= kGroupCount)
            return fail("vertex " + str(v) + " has region " + str(a.regions[v]) + " of " +
                        str(kGroupCount));
    }
    a.weights.resize(nv, kFeatureCount);
    for (uint32_t v = 0; v < nv; ++v)
        for (int f = 0; f < kFeatureCount; ++f) {
            const float w = r.f32();
            if (!std::isfinite(w)) return fail("weight of vertex " + str(v) + " is not finite");
            a.weights(v, f) = w;
        }
    if (!r.ok()) return fail(truncated);
    if (r.left() != 0) return fail(str(r.left()) + " bytes after the weights");
    return a;
}

}  // namespace

std::vector<uint8_t> serializeAvatarAsset(const AvatarAsset& a) {
    Writer w;
    const size_t nv = a.positions.size();
    w.u32(static_cast<uint32_t>(nv));
    w.u32(static_cast<uint32_t>(a.draws.size()));
    w.u32(static_cast<uint32_t>(a.materials.size()));
    w.u32(static_cast<uint32_t>(a.textures.size()));
    for (int v : a.features.vertex) w.u32(static_cast<uint32_t>(v));
    for (float e : a.eyeOpeningMm) w.f32(e);
    for (const Vec3f& p : {a.lookCentre, a.pivot})
        for (int k = 0; k < 3; ++k) w.f32(p[k]);
    for (const AvatarAssetTexture& t : a.textures) {
        w.u32(t.width);
        w.u32(t.height);
        w.raw(t.rgba.data(), t.rgba.size());
    }
    for (const AvatarAssetMaterial& m : a.materials) {
        for (int k = 0; k < 4; ++k) w.f32(m.baseColor[k]);
        w.u32(static_cast<uint32_t>(m.texture));
        w.u32(static_cast<uint32_t>(m.look));
    }
    for (const AvatarAssetDraw& d : a.draws) {
        w.u32(d.material);
        w.u32(static_cast<uint32_t>(d.indices.size()));
        for (uint32_t i : d.indices) w.u32(i);
    }
    for (size_t v = 0; v < nv; ++v) {
        for (int k = 0; k < 3; ++k) w.f32(a.positions[v][k]);
        for (int k = 0; k < 3; ++k) w.f32(a.normals[v][k]);
        for (int k = 0; k < 2; ++k) w.f32(a.uvs[v][k]);
        w.bytes.push_back(a.regions[v]);
    }
    for (size_t v = 0; v < nv; ++v)
        for (int f = 0; f < kFeatureCount; ++f) w.f32(a.weights(Eigen::Index(v), f));

    Writer out;
    out.raw(reinterpret_cast<const uint8_t*>(kMagic), 4);
    out.u32(kAvatarAssetVersion);
    out.u32(static_cast<uint32_t>(w.bytes.size()));
    out.u32(crc32(w.bytes));
    out.bytes.insert(out.bytes.end(), w.bytes.begin(), w.bytes.end());
    return std::move(out.bytes);
}

Status writeAvatarAsset(const std::string& path, const AvatarAsset& asset) {
    const std::vector<uint8_t> bytes = serializeAvatarAsset(asset);
    // Written beside the target and renamed over it, so a reader never sees half a file.
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return fail(path + ": cannot write: " + std::strerror(errno));
        out.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
        out.close();
        if (!out) {
            std::remove(tmp.c_str());
            return fail(path + ": write failed");
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        std::remove(tmp.c_str());
        return fail(path + ": cannot write: " + why);
    }
    return {};
}

Result<AvatarAsset> parseAvatarAsset(std::span<const uint8_t> b, const std::string& name) {
    auto bad = [&](const std::string& why) { return fail(name + ": " + why); };
    if (b.size() < kAvatarAssetHeaderBytes)
        return bad("truncated: " + str(b.size()) + " bytes, less than the 16-byte header");
    if (std::memcmp(b.data(), kMagic, 4) != 0) return bad("not a prepared avatar (magic)");
    if (const uint32_t version = readLe32(b.data() + 4); version != kAvatarAssetVersion)
        return bad("version " + str(version) + " (this build reads " + str(kAvatarAssetVersion) +
                   ")");
    const uint64_t payload = readLe32(b.data() + 8);
    const uint64_t have = b.size() - kAvatarAssetHeaderBytes;
    if (payload > have)
        return bad("truncated: the header says " + str(payload) + " payload bytes, there are " +
                   str(have));
    if (payload < have) return bad(str(have - payload) + " bytes after the payload");
    const std::span<const uint8_t> body = b.subspan(kAvatarAssetHeaderBytes);
    if (crc32(body) != readLe32(b.data() + 12)) return bad("checksum mismatch (damaged file)");
    Reader r(body);
    auto asset = parsePayload(r);
    if (!asset) return bad(asset.error());
    return asset;
}

Result<AvatarAsset> loadAvatarAsset(const std::string& path) {
    auto bytes = readRegularFile(path, kAvatarAssetMaxBytes);
    if (!bytes) return Error{bytes.error()};
    return parseAvatarAsset(
        std::span(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size()), path);
}

}  // namespace am::render
