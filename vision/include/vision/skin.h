// Non-parametric HT skin-colour model (METHOD.md section 1.1).
//
// Each pixel's hue H (HSI) and tint T (TSL) index a 2D table P(skin | H, T): a histogram of
// labelled skin pixels divided by the histogram of all pixels of the same training images
// (no Gaussian, no parametric fit), trained offline by `avatar-tool train-skin`.
//
// Both angles are computed from the camera's chroma planes alone. With BT.601 the colour
// differences R-G, R-B, G-B are linear in (U-128, V-128) and do not depend on Y, and both H
// and T are functions of those differences only (TSL's tint is the angle of (r-1/3, g-1/3),
// in which R+G+B cancels). So the detector precomputes, once at load, a 256x256 table from
// (U, V) to P(skin): per pixel that is one look-up, no RGB conversion. A consequence worth
// knowing: H and T are both functions of the chroma direction, so the (H, T) pairs lie on a
// curve and the 2D table carries no saturation information. The model therefore adds a
// gate, learned from the skin samples, on chroma magnitude and luma (grey, black and
// blown-out pixels have no reliable hue and are never skin).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/result.h"
#include "vision/yuv.h"

namespace am::vision {

// HSI hue in degrees [0, 360) and TSL tint in [0, 1). Both are 0 for a grey pixel.
struct HueTint {
    float hue = 0;
    float tint = 0;
};

// From RGB in any consistent scale (only differences of the channels matter).
HueTint hueTintFromRgb(float r, float g, float b);
// From BT.601 limited-range YCbCr: only u (Cb) and v (Cr) matter.
HueTint hueTintFromYuv(uint8_t u, uint8_t v);
// Distance of (u, v) from the grey point (128, 128), in 8-bit chroma units.
float chromaMagnitude(uint8_t u, uint8_t v);

// Planar 4:2:0 image owned by the caller, for stills and tests (camera frames arrive as
// YuvView). Chroma planes are (w+1)/2 x (h+1)/2.
struct Yuv420Image {
    GrayImage y, u, v;
    YuvView view() const { return {y.view(), u.view(), v.view(), 0}; }
};
// RGB -> BT.601 limited range (Y 16..235, C 16..240), chroma from the mean of each 2x2 block,
// as cameras deliver it.
void rgbToYuv420(const RgbImage& rgb, Yuv420Image& out);
// A grey image as YUV with neutral chroma (u = v = 128).
void grayToYuv420(GrayView gray, Yuv420Image& out);

// Pixels outside these ranges get probability 0, whatever the table says.
struct SkinGate {
    uint8_t minChroma = 6;  // |(u,v) - (128,128)| in 8-bit units
    uint8_t maxChroma = 80;
    uint8_t minLuma = 30;  // Y, limited range
    uint8_t maxLuma = 250;
};

class SkinModel {
public:
    static constexpr uint32_t kKind = 0x5448'4B53;  // fourcc('S', 'K', 'H', 'T')
    static constexpr uint32_t kVersion = 1;
    static constexpr int kHueBins = 64;   // 5.625 degrees a bin
    static constexpr int kTintBins = 64;  // 1/64 a bin

    SkinModel() = default;
    // table: kHueBins x kTintBins probabilities scaled to 0..255, row-major by hue bin.
    static Result<SkinModel> fromTable(std::span<const uint8_t> table, const SkinGate& gate);
    static Result<SkinModel> fromBytes(std::span<const uint8_t> payload, const std::string& name);
    static Result<SkinModel> load(const std::string& path);
    std::vector<uint8_t> toBytes() const;
    Status save(const std::string& path) const;

    static int hueBin(float hue);
    static int tintBin(float tint);

    // P(skin) * 255 from the table alone (no gate).
    uint8_t tableProbability(const HueTint& ht) const;
    // P(skin) * 255 of one pixel, gate included.
    uint8_t probability(uint8_t y, uint8_t u, uint8_t v) const {
        const unsigned i = (static_cast<unsigned>(u) << 8) | v;
        if (y < gate_.minLuma || y > maxLuma_[i]) return 0;
        return uvLut_[i];
    }

    // Saturation gate (a runtime setting, not stored in the asset): a pixel is skin only when
    // chroma magnitude / (Y - 16) >= s. H and T carry no saturation, so a bright, faintly
    // tinted wall has the hue of skin; its saturation does not (labelled skin of the training
    // photos: 1st percentile 0.06, 5th 0.11; a warm white wall about 0.07). 0 turns it off.
    void setMinSaturation(float s);
    float minSaturation() const { return minSaturation_; }

    // out(x, y) = mean P(skin) * 255 over the step x step block of chroma pixels at
    // (x * step, y * step); out is (cw / step) x (ch / step) for chroma size cw x ch.
    // Luma is sampled at the top-left pixel of each 2x2 block. Does not allocate once out
    // is large enough.
    void probabilityMap(const YuvView& frame, int step, GrayImage& out) const;

    std::span<const uint8_t> table() const { return table_; }
    const SkinGate& gate() const { return gate_; }
    bool empty() const { return table_.empty(); }

private:
    void buildLut();

    std::vector<uint8_t> table_;    // kHueBins * kTintBins
    std::vector<uint8_t> uvLut_;    // 65536, index (u << 8) | v, gate on chroma included
    std::vector<uint8_t> maxLuma_;  // 65536, index (u << 8) | v: luma gate and saturation gate
    SkinGate gate_;
    float minSaturation_ = 0;
};

// Accumulates labelled pixels and builds the table: P = smooth(skin) / smooth(all), scaled
// so that the most skin-like bin is 255 (the stored value is P relative to its maximum).
class SkinTrainer {
public:
    SkinTrainer();
    // mask: same size as the chroma planes, nonzero = skin; every pixel is counted in the
    // "all" histogram, masked ones in the skin histogram too.
    void addImage(const YuvView& frame, GrayView chromaMask);
    void addPixel(uint8_t y, uint8_t u, uint8_t v, bool skin);

    struct Options {
        double smoothSigmaBins = 1.0;    // Gaussian blur of both histograms, in bins
        double minAllCount = 20.0;       // bins seen fewer times (after blur) get P = 0
        double gateLowPercentile = 1.0;  // skin chroma / luma percentiles for the gate
        double gateHighPercentile = 99.5;
    };
    Result<SkinModel> build(const Options& options) const;
    Result<SkinModel> build() const { return build(Options{}); }

    uint64_t skinCount() const { return skinTotal_; }
    uint64_t allCount() const { return allTotal_; }

private:
    // Counts by (u << 8) | v of pixels inside the default luma gate; the chroma gate and
    // the (H, T) binning are applied in build().
    std::vector<uint64_t> uvSkin_, uvAll_;
    std::vector<uint64_t> skinLuma_;  // 256-bin luma histogram of skin pixels
    uint64_t skinTotal_ = 0, allTotal_ = 0;
};

}  // namespace am::vision
