// The skin table's training (avatar-tool train-skin): histograms of labelled skin and of all
// pixels, smoothed, and their ratio. Apart from the table's use so that the firmware, which
// only looks skin up, does not link it.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "vision/skin.h"

namespace am::vision {

SkinTrainer::SkinTrainer() : uvSkin_(65536, 0), uvAll_(65536, 0), skinLuma_(256, 0) {}

void SkinTrainer::addPixel(uint8_t y, uint8_t u, uint8_t v, bool skin) {
    const SkinGate defaults;
    if (skin) {
        ++skinLuma_[y];
        ++skinTotal_;
    }
    if (y < defaults.minLuma || y > defaults.maxLuma) return;
    const unsigned i = (static_cast<unsigned>(u) << 8) | v;
    ++uvAll_[i];
    ++allTotal_;
    if (skin) ++uvSkin_[i];
}

void SkinTrainer::addImage(const YuvView& frame, GrayView chromaMask) {
    const int cw = frame.u.width(), ch = frame.u.height();
    for (int cy = 0; cy < ch; ++cy)
        for (int cx = 0; cx < cw; ++cx) {
            const int ly = std::min(2 * cy, frame.y.height() - 1);
            const int lx = std::min(2 * cx, frame.y.width() - 1);
            const bool skin =
                !chromaMask.empty() && chromaMask.contains(cx, cy) && chromaMask(cx, cy) != 0;
            addPixel(frame.y(lx, ly), frame.u(cx, cy), frame.v(cx, cy), skin);
        }
}

namespace {

uint8_t percentile(std::span<const uint64_t> hist, double pct) {
    uint64_t total = 0;
    for (uint64_t c : hist) total += c;
    if (total == 0) return 0;
    const double target = pct / 100.0 * static_cast<double>(total);
    uint64_t acc = 0;
    for (size_t i = 0; i < hist.size(); ++i) {
        acc += hist[i];
        if (static_cast<double>(acc) >= target)
            return static_cast<uint8_t>(std::min<size_t>(i, 255));
    }
    return static_cast<uint8_t>(hist.size() - 1);
}

// Separable Gaussian blur on a hue x tint grid; hue wraps around, tint wraps too (both are
// angles).
std::vector<double> blur(const std::vector<double>& in, double sigma) {
    if (sigma <= 0) return in;
    const int r = static_cast<int>(std::ceil(3 * sigma));
    std::vector<double> k(2 * r + 1);
    double ks = 0;
    for (int i = -r; i <= r; ++i) ks += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
    for (double& v : k) v /= ks;
    const int H = SkinModel::kHueBins, T = SkinModel::kTintBins;
    std::vector<double> tmp(in.size(), 0.0), out(in.size(), 0.0);
    for (int h = 0; h < H; ++h)
        for (int t = 0; t < T; ++t) {
            double s = 0;
            for (int i = -r; i <= r; ++i) s += k[i + r] * in[((h + i + H) % H) * T + t];
            tmp[h * T + t] = s;
        }
    for (int h = 0; h < H; ++h)
        for (int t = 0; t < T; ++t) {
            double s = 0;
            for (int i = -r; i <= r; ++i) s += k[i + r] * tmp[h * T + (t + i + T) % T];
            out[h * T + t] = s;
        }
    return out;
}

}  // namespace

Result<SkinModel> SkinTrainer::build(const Options& options) const {
    if (skinTotal_ == 0) return fail("skin training: no skin pixels were given");
    // Gate from the skin samples' chroma magnitude and luma percentiles.
    std::vector<uint64_t> chromaHist(256, 0);
    for (int i = 0; i < 65536; ++i) {
        if (uvSkin_[i] == 0) continue;
        const int c = static_cast<int>(
            chromaMagnitude(static_cast<uint8_t>(i >> 8), static_cast<uint8_t>(i & 0xFF)));
        chromaHist[std::min(c, 255)] += uvSkin_[i];
    }
    const SkinGate defaults;
    SkinGate gate;
    gate.minChroma =
        std::max(defaults.minChroma, percentile(chromaHist, options.gateLowPercentile));
    // Histogram bins floor the magnitude: the upper bound is the bin's top.
    gate.maxChroma = static_cast<uint8_t>(
        std::clamp(static_cast<int>(percentile(chromaHist, options.gateHighPercentile)) + 1,
                   static_cast<int>(gate.minChroma), 255));
    gate.minLuma = std::max(defaults.minLuma, percentile(skinLuma_, options.gateLowPercentile));
    gate.maxLuma = defaults.maxLuma;

    const int H = SkinModel::kHueBins, T = SkinModel::kTintBins;
    std::vector<double> skin(H * T, 0.0), all(H * T, 0.0);
    for (int i = 0; i < 65536; ++i) {
        if (uvAll_[i] == 0) continue;
        const uint8_t u = static_cast<uint8_t>(i >> 8), v = static_cast<uint8_t>(i & 0xFF);
        const float c = chromaMagnitude(u, v);
        if (c < gate.minChroma || c > gate.maxChroma) continue;
        const HueTint ht = hueTintFromYuv(u, v);
        const int bin = SkinModel::hueBin(ht.hue) * T + SkinModel::tintBin(ht.tint);
        all[bin] += static_cast<double>(uvAll_[i]);
        skin[bin] += static_cast<double>(uvSkin_[i]);
    }
    const std::vector<double> s = blur(skin, options.smoothSigmaBins);
    const std::vector<double> a = blur(all, options.smoothSigmaBins);
    // P(skin | H, T) on the training images, then scaled so the most skin-like bin is 255:
    // the training images' skin share (a few percent) is not the kiosk's prior, so the
    // detector thresholds the relative value.
    std::vector<double> ratio(H * T, 0.0);
    double maxRatio = 0;
    for (int i = 0; i < H * T; ++i) {
        if (a[i] < options.minAllCount) continue;
        ratio[i] = s[i] / a[i];
        maxRatio = std::max(maxRatio, ratio[i]);
    }
    if (maxRatio <= 0) return fail("skin training: no bin has enough samples");
    std::vector<uint8_t> table(H * T, 0);
    for (int i = 0; i < H * T; ++i)
        table[i] = static_cast<uint8_t>(std::clamp(255.0 * ratio[i] / maxRatio + 0.5, 0.0, 255.0));
    return SkinModel::fromTable(table, gate);
}

}  // namespace am::vision
