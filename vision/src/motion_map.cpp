#include "motion_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

namespace am::vision {
namespace {

// Block means and energies are held in 1/16 grey level: a 4x4 block's mean of sensor noise
// moves by a fraction of a level.
constexpr int kSubLevels = 16;

}  // namespace

void MotionMap::reset() {
    havePrevious_ = false;
    compared_ = 0;
}

void MotionMap::update(GrayView luma, int cell, int64_t timestampUs) {
    cell = std::max(1, cell);
    const int w = luma.width() / cell, h = luma.height() / cell;
    if (w < 1 || h < 1) {
        reset();
        return;
    }
    const bool restart = !havePrevious_ || cell != cell_ || w != previous_.width() ||
                         h != previous_.height() || timestampUs < lastUs_ ||
                         timestampUs - lastUs_ > params_.maxGapUs;
    if (restart) {
        previous_.resize(w, h);
        energy_.resize(w, h);
        energy_.fill(0);
        compared_ = 0;
    }
    cell_ = cell;
    lastUs_ = timestampUs;
    const unsigned area = static_cast<unsigned>(cell * cell);
    const auto decay = static_cast<unsigned>(std::lround(params_.decay * 256));
    // A block row's sums: first down its `cell` luma rows, column by column (whole rows at a
    // time, which the compiler vectorises), then across each block's `cell` columns.
    const size_t rowPixels = static_cast<size_t>(w) * static_cast<size_t>(cell);
    columnSums_.resize(rowPixels);  // allocates only when the frame grows
    uint32_t* column = columnSums_.data();
    for (int by = 0; by < h; ++by) {
        const uint8_t* first = luma.row(by * cell);
        for (size_t x = 0; x < rowPixels; ++x) column[x] = first[x];
        for (int j = 1; j < cell; ++j) {
            const uint8_t* src = luma.row(by * cell + j);
            for (size_t x = 0; x < rowPixels; ++x) column[x] += src[x];
        }
        uint16_t* prev = previous_.row(by);
        uint16_t* e = energy_.row(by);
        for (int bx = 0; bx < w; ++bx) {
            unsigned sum = 0;
            const uint32_t* block = column + static_cast<size_t>(bx) * static_cast<size_t>(cell);
            for (int i = 0; i < cell; ++i) sum += block[i];
            const auto mean = static_cast<uint16_t>(sum * kSubLevels / area);
            if (!restart) {
                const unsigned change = static_cast<unsigned>(std::abs(mean - prev[bx]));
                e[bx] = static_cast<uint16_t>(std::max(e[bx] * decay >> 8, change));
            }
            prev[bx] = mean;
        }
    }
    havePrevious_ = true;
    if (!restart) ++compared_;
    buildMask();
}

void MotionMap::buildMask() {
    const int w = energy_.width(), h = energy_.height();
    mask_.resize(w, h);
    // The median energy through a histogram of whole grey levels (the noise is a few levels).
    std::array<int, 256> histogram{};
    for (int y = 0; y < h; ++y) {
        const uint16_t* e = energy_.row(y);
        for (int x = 0; x < w; ++x) ++histogram[std::min(255, e[x] / kSubLevels)];
    }
    int median = 0;
    for (int seen = 0; median < 255; ++median) {
        seen += histogram[static_cast<size_t>(median)];
        if (2 * seen >= w * h) break;
    }
    const float level =
        params_.noiseFactor * (static_cast<float>(median) + 0.5f) + params_.floorLevels;
    const auto threshold = static_cast<unsigned>(level * kSubLevels);
    for (int y = 0; y < h; ++y) {
        const uint16_t* e = energy_.row(y);
        uint8_t* m = mask_.row(y);
        for (int x = 0; x < w; ++x) m[x] = e[x] > threshold ? 1 : 0;
    }
}

}  // namespace am::vision
