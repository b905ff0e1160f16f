#include "vision/skin.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "asset_file.h"

namespace am::vision {

// The header spells the kind as a number so that it needs no asset_file.h.
static_assert(SkinModel::kKind == fourcc('S', 'K', 'H', 'T'));
namespace {

// BT.601 colour differences from centred chroma (the 1.164 luma gain cancels).
struct Diffs {
    float rg, rb, gb;
};
Diffs diffsFromUv(float cu, float cv) {
    const float r = 1.596f * cv;
    const float g = -0.392f * cu - 0.813f * cv;
    const float b = 2.017f * cu;
    return {r - g, r - b, g - b};
}

HueTint hueTintFromDiffs(float rg, float rb, float gb) {
    HueTint ht;
    // HSI hue: theta = atan2(sqrt(3) (G - B), (R - G) + (R - B)).
    const float hy = std::sqrt(3.0f) * gb;
    const float hx = rg + rb;
    if (std::fabs(hx) < 1e-6f && std::fabs(hy) < 1e-6f) return ht;
    float h = std::atan2(hy, hx) * (180.0f / std::numbers::pi_v<float>);
    if (h < 0) h += 360.0f;
    if (h >= 360.0f) h -= 360.0f;
    ht.hue = h;
    // TSL tint: r' = (2R - G - B) / 3S, g' = (2G - R - B) / 3S; S cancels in r'/g'.
    const float rp = rg + rb;  // 2R - G - B
    const float gp = gb - rg;  // 2G - R - B
    const float twoPi = 2.0f * std::numbers::pi_v<float>;
    if (gp > 0)
        ht.tint = std::atan(rp / gp) / twoPi + 0.25f;
    else if (gp < 0)
        ht.tint = std::atan(rp / gp) / twoPi + 0.75f;
    else
        ht.tint = 0;
    if (ht.tint >= 1.0f) ht.tint -= 1.0f;
    return ht;
}

uint8_t clampU8(float v) {
    return static_cast<uint8_t>(std::clamp(v + 0.5f, 0.0f, 255.0f));
}

}  // namespace

HueTint hueTintFromRgb(float r, float g, float b) {
    return hueTintFromDiffs(r - g, r - b, g - b);
}

HueTint hueTintFromYuv(uint8_t u, uint8_t v) {
    const Diffs d = diffsFromUv(static_cast<float>(u) - 128.0f, static_cast<float>(v) - 128.0f);
    return hueTintFromDiffs(d.rg, d.rb, d.gb);
}

float chromaMagnitude(uint8_t u, uint8_t v) {
    const float cu = static_cast<float>(u) - 128.0f, cv = static_cast<float>(v) - 128.0f;
    return std::sqrt(cu * cu + cv * cv);
}

void rgbToYuv420(const RgbImage& rgb, Yuv420Image& out) {
    const int w = rgb.width, h = rgb.height;
    const int cw = (w + 1) / 2, ch = (h + 1) / 2;
    out.y.resize(w, h);
    out.u.resize(cw, ch);
    out.v.resize(cw, ch);
    for (int y = 0; y < h; ++y) {
        const uint8_t* s = rgb.row(y);
        uint8_t* d = out.y.row(y);
        for (int x = 0; x < w; ++x)
            d[x] =
                clampU8(16.0f + 0.257f * s[3 * x] + 0.504f * s[3 * x + 1] + 0.098f * s[3 * x + 2]);
    }
    for (int cy = 0; cy < ch; ++cy) {
        for (int cx = 0; cx < cw; ++cx) {
            float r = 0, g = 0, b = 0;
            int n = 0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    const int x = 2 * cx + dx, y = 2 * cy + dy;
                    if (x >= w || y >= h) continue;
                    const uint8_t* p = rgb.row(y) + 3 * x;
                    r += p[0];
                    g += p[1];
                    b += p[2];
                    ++n;
                }
            r /= n;
            g /= n;
            b /= n;
            out.u(cx, cy) = clampU8(128.0f - 0.148f * r - 0.291f * g + 0.439f * b);
            out.v(cx, cy) = clampU8(128.0f + 0.439f * r - 0.368f * g - 0.071f * b);
        }
    }
}

void grayToYuv420(GrayView gray, Yuv420Image& out) {
    const int w = gray.width(), h = gray.height();
    out.y.resize(w, h);
    for (int y = 0; y < h; ++y) std::copy_n(gray.row(y), w, out.y.row(y));
    out.u.resize((w + 1) / 2, (h + 1) / 2);
    out.v.resize((w + 1) / 2, (h + 1) / 2);
    out.u.fill(128);
    out.v.fill(128);
}

int SkinModel::hueBin(float hue) {
    return std::clamp(static_cast<int>(hue * (kHueBins / 360.0f)), 0, kHueBins - 1);
}
int SkinModel::tintBin(float tint) {
    return std::clamp(static_cast<int>(tint * kTintBins), 0, kTintBins - 1);
}

Result<SkinModel> SkinModel::fromTable(std::span<const uint8_t> table, const SkinGate& gate) {
    if (table.size() != static_cast<size_t>(kHueBins * kTintBins))
        return fail("skin table: expected " + std::to_string(kHueBins * kTintBins) + " bins, got " +
                    std::to_string(table.size()));
    if (gate.minChroma > gate.maxChroma || gate.minLuma > gate.maxLuma)
        return fail("skin table: gate ranges are empty");
    SkinModel m;
    m.table_.assign(table.begin(), table.end());
    m.gate_ = gate;
    m.buildLut();
    return m;
}

void SkinModel::setMinSaturation(float s) {
    minSaturation_ = std::max(0.0f, s);
    maxLuma_.assign(65536, gate_.maxLuma);
    if (minSaturation_ <= 0) return;
    for (int u = 0; u < 256; ++u)
        for (int v = 0; v < 256; ++v) {
            const float c = chromaMagnitude(static_cast<uint8_t>(u), static_cast<uint8_t>(v));
            const float top =
                std::min(static_cast<float>(gate_.maxLuma), 16.0f + c / minSaturation_);
            maxLuma_[(u << 8) | v] = static_cast<uint8_t>(std::clamp(top, 0.0f, 255.0f));
        }
}

void SkinModel::buildLut() {
    setMinSaturation(minSaturation_);
    uvLut_.assign(65536, 0);
    for (int u = 0; u < 256; ++u)
        for (int v = 0; v < 256; ++v) {
            const float c = chromaMagnitude(static_cast<uint8_t>(u), static_cast<uint8_t>(v));
            if (c < gate_.minChroma || c > gate_.maxChroma) continue;
            uvLut_[(u << 8) | v] =
                tableProbability(hueTintFromYuv(static_cast<uint8_t>(u), static_cast<uint8_t>(v)));
        }
}

uint8_t SkinModel::tableProbability(const HueTint& ht) const {
    if (table_.empty()) return 0;
    return table_[hueBin(ht.hue) * kTintBins + tintBin(ht.tint)];
}

// Payload v1: u16 hue bins, u16 tint bins, u8 minChroma, maxChroma, minLuma, maxLuma,
// then hueBins * tintBins bytes.
std::vector<uint8_t> SkinModel::toBytes() const {
    ByteWriter w;
    w.u16(kHueBins);
    w.u16(kTintBins);
    w.u8(gate_.minChroma);
    w.u8(gate_.maxChroma);
    w.u8(gate_.minLuma);
    w.u8(gate_.maxLuma);
    w.raw(table_);
    return w.bytes();
}

Result<SkinModel> SkinModel::fromBytes(std::span<const uint8_t> payload, const std::string& name) {
    ByteReader r(payload);
    const int hb = r.read<uint16_t>(), tb = r.read<uint16_t>();
    SkinGate gate;
    gate.minChroma = r.read<uint8_t>();
    gate.maxChroma = r.read<uint8_t>();
    gate.minLuma = r.read<uint8_t>();
    gate.maxLuma = r.read<uint8_t>();
    if (!r.ok()) return fail(name + ": skin table header truncated");
    if (hb != kHueBins || tb != kTintBins)
        return fail(name + ": skin table is " + std::to_string(hb) + "x" + std::to_string(tb) +
                    " bins, this build uses " + std::to_string(kHueBins) + "x" +
                    std::to_string(kTintBins));
    if (r.remaining() != static_cast<size_t>(hb * tb))
        return fail(name + ": skin table payload has " + std::to_string(r.remaining()) +
                    " table bytes, expected " + std::to_string(hb * tb));
    std::vector<uint8_t> table(static_cast<size_t>(hb * tb));
    r.raw(table);
    auto m = fromTable(table, gate);
    if (!m) return fail(name + ": " + m.error());
    return m;
}

Result<SkinModel> SkinModel::load(const std::string& path) {
    auto payload = readAssetFile(path, kKind, kVersion);
    if (!payload) return fail(payload.error());
    return fromBytes(*payload, path);
}

Status SkinModel::save(const std::string& path) const {
    return writeAssetFile(path, kKind, kVersion, toBytes());
}

void SkinModel::probabilityMap(const YuvView& frame, int step, GrayImage& out) const {
    step = std::max(step, 1);
    const int mw = frame.u.width() / step, mh = frame.u.height() / step;
    out.resize(mw, mh);
    const uint8_t* lut = uvLut_.data();
    const uint8_t* maxLuma = maxLuma_.data();
    const int n = step * step;
    for (int my = 0; my < mh; ++my) {
        uint8_t* o = out.row(my);
        for (int mx = 0; mx < mw; ++mx) {
            unsigned sum = 0;
            for (int dy = 0; dy < step; ++dy) {
                const int cy = my * step + dy;
                const uint8_t* u = frame.u.row(cy) + mx * step;
                const uint8_t* v = frame.v.row(cy) + mx * step;
                const int ly = std::min(2 * cy, frame.y.height() - 1);
                const uint8_t* yl = frame.y.row(ly);
                for (int dx = 0; dx < step; ++dx) {
                    const int lx = std::min(2 * (mx * step + dx), frame.y.width() - 1);
                    const uint8_t yv = yl[lx];
                    const unsigned i = (static_cast<unsigned>(u[dx]) << 8) | v[dx];
                    const bool lumaOk = yv >= gate_.minLuma && yv <= maxLuma[i];
                    sum += lumaOk ? lut[i] : 0u;
                }
            }
            o[mx] = static_cast<uint8_t>(sum / static_cast<unsigned>(n));
        }
    }
}

}  // namespace am::vision
