// 68-point facial landmarks by a supervised-descent cascade (Xiong & De la Torre, "Supervised
// Descent Method", CVPR 2013), sized for the 20 labelled faces we have.
//
// Geometry. Everything is normalised to the face box: a shape is 68 points in box units
// (u = (x - x0) / w with x0 = box.x - 0.5, the left edge of the box's first pixel; likewise
// v), and the image is resampled once per fit into a canonical crop in which the box is
// canonical x canonical pixels with a margin around it. So the descriptors, the regressors
// and the training targets do not depend on the face's size in the picture; a 40 px face
// and a 400 px one look the same to the cascade. Shrinking crops are area-averaged first
// (integer blocks), then bilinearly sampled, so big faces do not alias.
//
// Descriptor. In the crop, the gradient (central differences) of every pixel votes its
// magnitude into `bins` signed orientation channels (split linearly between the two nearest
// bins); each channel gets an integral image. Around each current point, cells x cells
// square cells each give one histogram: a cell sum is four bilinear look-ups of the integral
// images, which is the exact area integral of the piecewise-constant channel over a cell at
// a sub-pixel position, so the descriptor moves smoothly with the point (SDM needs that: it
// learns a linearised descent direction). Each point's histogram block is normalised by
// sqrt(|h|^2 + eps^2), eps = 0.2 x the mean block norm of the face: contrast does not matter,
// and flat skin does not blow its noise up to unit length. Cells are large at the first
// stage (the start can be 15% of the box away) and shrink at later stages.
//
// Regressors. Stage s: shape += B_s^T (W_s^T phi(shape) + b_s), where B_s are the first
// `modes` principal directions of the stage's training targets (true shape - current shape)
// and W_s their ridge regression on the descriptors (Eigen, the dual N x N system when there
// are fewer samples than descriptor dimensions). Regressing a few directions, not 136
// coordinates, keeps the model small and the updates shape-like with so few faces.
//
// Training data (trainLandmarks, landmark_training.cpp): every face, and its mirror image (a
// reflected crop frame plus the left/right permutation of the points, kIbug68Mirror), from many
// random boxes: the landmark box shifted, scaled, stretched and rotated as a detector's box would
// be. The weights are quantised (int8 or int16, one scale per mode) before each stage's training
// shapes are updated, so the trained cascade is exactly what a reload gives.
//
// Runtime cost (per face): the crop resample (C^2 bilinear samples, C = canonical + 2 margin,
// plus an area pass over the box region when it shrinks), C^2 gradients and bins x C^2
// integral-image adds, then per stage 68 x (cells + 1)^2 x bins bilinear look-ups and a
// descriptor x modes matrix-vector product. No allocation: every buffer is sized at load.
// Accuracy and time as measured: assets/README-vision.md ("landmarks.bin").
#include "vision/landmarks.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "asset_file.h"
#include "landmark_layout.h"

namespace am::vision {

// The header spells the kind as a number so that it needs no asset_file.h.
static_assert(LandmarkDetector::kKind == fourcc('L', 'M', '6', '8'));
namespace {

// The smallest and largest x and y of a shape's points.
struct Extent {
    float ax = 1e30f, ay = 1e30f, bx = -1e30f, by = -1e30f;
};
Extent extentOf(const Shape68& shape) {
    Extent e;
    for (const Eigen::Vector2f& p : shape) {
        e.ax = std::min(e.ax, p.x());
        e.bx = std::max(e.bx, p.x());
        e.ay = std::min(e.ay, p.y());
        e.by = std::max(e.by, p.y());
    }
    return e;
}

// atan2 in [-pi, pi] to about 0.004 rad (a polynomial on the first octant): exact angles do
// not matter for histograms of 8 to 16 bins, and it keeps the per-pixel work cheap.
float fastAtan2(float y, float x) {
    const float ax = std::fabs(x), ay = std::fabs(y);
    const float mx = std::max(ax, ay);
    if (mx == 0) return 0;
    const float t = std::min(ax, ay) / mx;
    constexpr float kPi4 = std::numbers::pi_v<float> / 4;
    float a = kPi4 * t + 0.273f * t * (1 - t);
    if (ay > ax) a = std::numbers::pi_v<float> / 2 - a;
    if (x < 0) a = std::numbers::pi_v<float> - a;
    return y < 0 ? -a : a;
}
}  // namespace

std::array<Eigen::Vector2f, kFeatureCount> featurePoints(const Shape68& shape) {
    std::array<Eigen::Vector2f, kFeatureCount> out;
    for (int i = 0; i < kFeatureCount; ++i) {
        const Ibug68Source s = kFeatureFromIbug68[i];
        out[i] = 0.5f * (shape[s.a] + shape[s.b]);
    }
    return out;
}

float landmarkNme(const Shape68& estimate, const Shape68& truth, std::span<const int> points) {
    const float iod = (truth[36] - truth[45]).norm();
    if (!(iod > 0)) return 0;
    double sum = 0;
    int n = 0;
    auto add = [&](int i) {
        sum += (estimate[i] - truth[i]).norm();
        ++n;
    };
    if (points.empty())
        for (int i = 0; i < kPoints; ++i) add(i);
    else
        for (int i : points) add(i);
    return n ? static_cast<float>(sum / n) / iod : 0.0f;
}

bool LandmarkDetector::loaded() const {
    return !stages_.empty() && !mean_.empty();
}

void LandmarkDetector::allocateScratch() {
    const int c = cropSize();
    shrunk_.assign(static_cast<size_t>(3 * c) * (3 * c), 0);
    crop_.assign(static_cast<size_t>(c) * c, 0);
    integral_.assign(static_cast<size_t>(c + 1) * (c + 1) * bins_, 0.0f);
    descriptor_.assign(descriptorSize(), 0.0f);
    int modes = 1;
    for (const Stage& s : stages_) modes = std::max(modes, s.modes);
    modes_.assign(modes, 0.0f);
    shape_.assign(kCoords, 0.0f);
    rawNorm_.assign(kPoints, 0.0f);
}

bool LandmarkDetector::prepareCrop(GrayView grey, const Frame& frame) {
    const int c = cropSize();
    const int W = grey.width(), H = grey.height();
    // The image region the crop covers (its corner pixels' outer edges), clipped.
    float minX = 1e30f, minY = 1e30f, maxX = -1e30f, maxY = -1e30f;
    for (float qy : {-0.5f, c - 0.5f})
        for (float qx : {-0.5f, c - 0.5f}) {
            const Eigen::Vector2f p = frame.a * Eigen::Vector2f(qx, qy) + frame.t;
            minX = std::min(minX, p.x());
            maxX = std::max(maxX, p.x());
            minY = std::min(minY, p.y());
            maxY = std::max(maxY, p.y());
        }
    if (!(maxX >= 0 && maxY >= 0 && minX <= W - 1 && minY <= H - 1)) return false;
    const int x0 = std::clamp(static_cast<int>(std::floor(minX)), 0, W - 1);
    const int x1 = std::clamp(static_cast<int>(std::ceil(maxX)), 0, W - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(minY)), 0, H - 1);
    const int y1 = std::clamp(static_cast<int>(std::ceil(maxY)), 0, H - 1);
    // Shrink by k x k blocks when one crop pixel spans k or more image pixels.
    const float step = std::min(frame.a.col(0).norm(), frame.a.col(1).norm());
    const int k = std::clamp(static_cast<int>(std::floor(step)), 1, 64);
    const int sw = (x1 - x0 + k) / k, sh = (y1 - y0 + k) / k;
    const size_t need = static_cast<size_t>(sw) * sh;
    if (need > shrunk_.size()) shrunk_.resize(need);  // only a rotated training frame gets here
    // Each block's sum is its k (or fewer) rows summed column by column first, then its k
    // (or fewer) column sums.
    const int span = x1 - x0 + 1;
    // Sized by the image's width, not this region's, so that a larger box allocates nothing.
    if (static_cast<size_t>(W) > columnSums_.size()) columnSums_.resize(static_cast<size_t>(W));
    uint32_t* __restrict colSum = columnSums_.data();
    for (int j = 0; j < sh; ++j) {
        const int ya = y0 + j * k, yb = std::min(ya + k, y1 + 1);
        uint8_t* dst = shrunk_.data() + static_cast<size_t>(j) * sw;
        if (k == 1) {
            std::copy_n(grey.row(ya) + x0, sw, dst);
            continue;
        }
        std::fill_n(colSum, span, 0u);
        for (int y = ya; y < yb; ++y) {
            const uint8_t* __restrict row = grey.row(y) + x0;
            for (int x = 0; x < span; ++x) colSum[x] += row[x];
        }
        for (int i = 0; i < sw; ++i) {
            const int xa = i * k, xb = std::min(xa + k, span);
            uint32_t sum = 0;
            for (int x = xa; x < xb; ++x) sum += colSum[x];
            const uint32_t n = static_cast<uint32_t>((yb - ya) * (xb - xa));
            dst[i] = static_cast<uint8_t>((sum + n / 2) / n);
        }
    }
    // Bilinear samples of the shrunk region at every crop pixel (edges replicated). Shrunk
    // pixel i covers image pixels x0 + k i .. x0 + k i + k - 1: its centre is at
    // x0 + k i + (k - 1) / 2.
    const float inv = 1.0f / static_cast<float>(k);
    const float offX = x0 + 0.5f * static_cast<float>(k - 1),
                offY = y0 + 0.5f * static_cast<float>(k - 1);
    const Eigen::Vector2f dx = frame.a.col(0) * inv;
    for (int j = 0; j < c; ++j) {
        const Eigen::Vector2f p0 = frame.a * Eigen::Vector2f(0.0f, static_cast<float>(j)) + frame.t;
        float sx = (p0.x() - offX) * inv, sy = (p0.y() - offY) * inv;
        uint8_t* out = crop_.data() + static_cast<size_t>(j) * c;
        for (int i = 0; i < c; ++i, sx += dx.x(), sy += dx.y()) {
            const float cx = std::clamp(sx, 0.0f, static_cast<float>(sw - 1));
            const float cy = std::clamp(sy, 0.0f, static_cast<float>(sh - 1));
            const int ix = std::min(static_cast<int>(cx), sw - 2 < 0 ? 0 : sw - 2);
            const int iy = std::min(static_cast<int>(cy), sh - 2 < 0 ? 0 : sh - 2);
            const float fx = sw > 1 ? cx - static_cast<float>(ix) : 0.0f;
            const float fy = sh > 1 ? cy - static_cast<float>(iy) : 0.0f;
            const uint8_t* r0 = shrunk_.data() + static_cast<size_t>(iy) * sw + ix;
            const uint8_t* r1 = sh > 1 ? r0 + sw : r0;
            const int dxs = sw > 1 ? 1 : 0;
            const float top = r0[0] + fx * static_cast<float>(r0[dxs] - r0[0]);
            const float bot = r1[0] + fx * static_cast<float>(r1[dxs] - r1[0]);
            out[i] = static_cast<uint8_t>(std::lround(top + fy * (bot - top)));
        }
    }
    // Orientation channels and their integral images, channel-interleaved: entry
    // ((y * (c + 1)) + x) * bins + b sums channel b over crop pixels [0, x) x [0, y).
    const int nb = bins_;
    const size_t rowLen = static_cast<size_t>(c + 1) * nb;
    std::fill_n(integral_.begin(), rowLen, 0.0f);
    const float binScale = static_cast<float>(nb) / (2.0f * std::numbers::pi_v<float>);
    for (int y = 0; y < c; ++y) {
        float acc[kMaxBins] = {};
        const float* above = integral_.data() + static_cast<size_t>(y) * rowLen;
        float* row = integral_.data() + static_cast<size_t>(y + 1) * rowLen;
        std::fill_n(row, nb, 0.0f);
        const uint8_t* cur = crop_.data() + static_cast<size_t>(y) * c;
        const uint8_t* up = y > 0 ? cur - c : cur;
        const uint8_t* down = y + 1 < c ? cur + c : cur;
        for (int x = 0; x < c; ++x) {
            if (x > 0 && x + 1 < c && y > 0 && y + 1 < c) {
                const float gx = static_cast<float>(cur[x + 1]) - static_cast<float>(cur[x - 1]);
                const float gy = static_cast<float>(down[x]) - static_cast<float>(up[x]);
                const float mag = std::sqrt(gx * gx + gy * gy);
                if (mag > 0) {
                    float pos = fastAtan2(gy, gx) * binScale;
                    if (pos < 0) pos += static_cast<float>(nb);
                    int b0 = static_cast<int>(pos);
                    const float f = pos - static_cast<float>(b0);
                    if (b0 >= nb) b0 -= nb;
                    const int b1 = b0 + 1 == nb ? 0 : b0 + 1;
                    acc[b0] += mag * (1 - f);
                    acc[b1] += mag * f;
                }
            }
            const float* a = above + static_cast<size_t>(x + 1) * nb;
            float* o = row + static_cast<size_t>(x + 1) * nb;
            for (int b = 0; b < nb; ++b) o[b] = a[b] + acc[b];
        }
    }
    return true;
}

void LandmarkDetector::describe(std::span<const float> shape, float cell, std::span<float> out) {
    const int c = cropSize(), nb = bins_, nc = cells_;
    const int stride = (c + 1) * nb;
    const int block = nc * nc * nb;
    const float lim = static_cast<float>(c);
    // Integral-image value of every channel at a continuous crop position (pixel centres at
    // integers, so table index = position + 0.5), bilinear, clamped to the crop.
    auto lookup = [&](float x, float y, float* v) {
        const float tx = std::clamp(x + 0.5f, 0.0f, lim), ty = std::clamp(y + 0.5f, 0.0f, lim);
        const int ix = std::min(static_cast<int>(tx), c - 1),
                  iy = std::min(static_cast<int>(ty), c - 1);
        const float fx = tx - static_cast<float>(ix), fy = ty - static_cast<float>(iy);
        const float* p00 =
            integral_.data() + static_cast<size_t>(iy) * stride + static_cast<size_t>(ix) * nb;
        const float* p01 = p00 + nb;
        const float* p10 = p00 + stride;
        const float* p11 = p10 + nb;
        const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy,
                    w11 = fx * fy;
        for (int b = 0; b < nb; ++b)
            v[b] = w00 * p00[b] + w01 * p01[b] + w10 * p10[b] + w11 * p11[b];
    };
    const float half = 0.5f * cell * static_cast<float>(nc);
    const float scale = static_cast<float>(canonical_), off = static_cast<float>(margin_);
    float corner[(kMaxCells + 1) * (kMaxCells + 1)][kMaxBins];
    double normSum = 0;
    for (int n = 0; n < kPoints; ++n) {
        const float qx = off + scale * shape[2 * n], qy = off + scale * shape[2 * n + 1];
        for (int b = 0; b <= nc; ++b)
            for (int a = 0; a <= nc; ++a)
                lookup(qx - half + cell * static_cast<float>(a),
                       qy - half + cell * static_cast<float>(b), corner[b * (nc + 1) + a]);
        float* h = out.data() + static_cast<size_t>(n) * block;
        float norm2 = 0;
        for (int b = 0; b < nc; ++b)
            for (int a = 0; a < nc; ++a) {
                const float* c00 = corner[b * (nc + 1) + a];
                const float* c01 = corner[b * (nc + 1) + a + 1];
                const float* c10 = corner[(b + 1) * (nc + 1) + a];
                const float* c11 = corner[(b + 1) * (nc + 1) + a + 1];
                float* o = h + (b * nc + a) * nb;
                for (int k = 0; k < nb; ++k) {
                    o[k] = std::max(0.0f, c11[k] - c01[k] - c10[k] + c00[k]);
                    norm2 += o[k] * o[k];
                }
            }
        rawNorm_[n] = std::sqrt(norm2);
        normSum += rawNorm_[n];
    }
    const float eps = 0.2f * static_cast<float>(normSum / kPoints) + 1e-3f;
    for (int n = 0; n < kPoints; ++n) {
        const float inv = 1.0f / std::sqrt(rawNorm_[n] * rawNorm_[n] + eps * eps);
        float* h = out.data() + static_cast<size_t>(n) * block;
        for (int k = 0; k < block; ++k) h[k] *= inv;
    }
}

void LandmarkDetector::applyStage(const Stage& stage, std::span<const float> descriptor,
                                  std::span<float> shape) {
    const int m = stage.modes, d = descriptorSize();
    float* y = modes_.data();
    std::copy_n(stage.bias.data(), m, y);
    const float* w = stage.weights.data();
    for (int i = 0; i < d; ++i, w += m) {
        const float x = descriptor[i];
        for (int j = 0; j < m; ++j) y[j] += x * w[j];
    }
    const float* basis = stage.basis.data();
    for (int j = 0; j < m; ++j, basis += kCoords)
        for (int i = 0; i < kCoords; ++i) shape[i] += y[j] * basis[i];
    // A point far outside the crop sees only replicated edge pixels; keep it in reach.
    const float lo = -static_cast<float>(margin_) / static_cast<float>(canonical_), hi = 1 - lo;
    for (int i = 0; i < kCoords; ++i) shape[i] = std::clamp(shape[i], lo, hi);
}

Shape68 LandmarkDetector::meanShapeIn(const Box& face) const {
    Shape68 out{};
    if (mean_.size() != kCoords) return out;
    for (int n = 0; n < kPoints; ++n)
        out[n] = {
            static_cast<float>(face.x) - 0.5f + mean_[2 * n] * static_cast<float>(face.w),
            static_cast<float>(face.y) - 0.5f + mean_[2 * n + 1] * static_cast<float>(face.h)};
    return out;
}

Status LandmarkDetector::fit(GrayView grey, const Box& face, Shape68& out) {
    if (!loaded()) return fail("landmarks: no model loaded");
    if (grey.empty()) return fail("landmarks: empty image");
    if (face.w < 8 || face.h < 8)
        return fail("landmarks: face box " + std::to_string(face.w) + "x" + std::to_string(face.h) +
                    " is too small (at least 8x8)");
    // At least half of the box must be inside the image: beyond that the crop is mostly
    // replicated edge pixels and the fit is a guess.
    const long ix = std::max(0, std::min(face.x + face.w, grey.width()) - std::max(face.x, 0));
    const long iy = std::max(0, std::min(face.y + face.h, grey.height()) - std::max(face.y, 0));
    if (2 * ix * iy < static_cast<long>(face.w) * face.h)
        return fail("landmarks: face box " + std::to_string(face.x) + "," + std::to_string(face.y) +
                    " " + std::to_string(face.w) + "x" + std::to_string(face.h) +
                    " is mostly outside the " + std::to_string(grey.width()) + "x" +
                    std::to_string(grey.height()) + " image");
    float x0 = static_cast<float>(face.x) - 0.5f, y0 = static_cast<float>(face.y) - 0.5f;
    float w = static_cast<float>(face.w), h = static_cast<float>(face.h);
    for (int pass = 0; pass < passes_; ++pass) {
        if (pass > 0) {
            // Re-box: the next pass starts from the bounding box of this pass's points, which
            // is much nearer the true landmark box than a detector's box is.
            const auto [ax, ay, bx, by] = extentOf(out);
            if (!(bx - ax >= 8 && by - ay >= 8)) break;
            x0 = ax - 0.5f;
            y0 = ay - 0.5f;
            w = bx - ax;
            h = by - ay;
        }
        Frame frame;
        const float sx = w / static_cast<float>(canonical_),
                    sy = h / static_cast<float>(canonical_);
        frame.a = Eigen::Vector2f(sx, sy).asDiagonal();
        frame.t = {x0 - static_cast<float>(margin_) * sx, y0 - static_cast<float>(margin_) * sy};
        if (!prepareCrop(grey, frame)) return fail("landmarks: face box is outside the image");
        std::copy(mean_.begin(), mean_.end(), shape_.begin());
        for (const Stage& stage : stages_) {
            describe(shape_, stage.cell, descriptor_);
            applyStage(stage, descriptor_, shape_);
        }
        for (int n = 0; n < kPoints; ++n)
            out[n] = {x0 + shape_[2 * n] * w, y0 + shape_[2 * n + 1] * h};
    }
    return {};
}

float LandmarkDetector::fixedPointDrift(GrayView grey, const Shape68& fitted, Shape68& refit) {
    const Box box = shapeBox(fitted);
    if (!fit(grey, box, refit)) return std::numeric_limits<float>::infinity();
    double sum = 0;
    for (int n = 0; n < kPoints; ++n) sum += (refit[n] - fitted[n]).squaredNorm();
    return static_cast<float>(std::sqrt(sum / kPoints)) / static_cast<float>(std::max(box.w, 1));
}

Box shapeBox(const Shape68& shape) {
    const auto [ax, ay, bx, by] = extentOf(shape);
    if (!(bx >= ax && by >= ay)) return Box{};
    const int x0 = static_cast<int>(std::floor(ax)), y0 = static_cast<int>(std::floor(ay));
    return Box{x0, y0, static_cast<int>(std::ceil(bx)) - x0, static_cast<int>(std::ceil(by)) - y0};
}

double eyeContrast(GrayView grey, const Shape68& s) {
    if (grey.width() < 3 || grey.height() < 3) return 0;
    auto at = [&](const Eigen::Vector2f& p) {
        const int x = std::clamp(static_cast<int>(std::lround(p.x())), 1, grey.width() - 2);
        const int y = std::clamp(static_cast<int>(std::lround(p.y())), 1, grey.height() - 2);
        int sum = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) sum += grey.row(y + dy)[x + dx];
        return sum / 9.0;
    };
    // Each eye's darkest sample: its six contour points and its centre (the iris). The mean
    // over the eye would count the white of the eye, which is brighter than dark skin.
    double eyes = 0;
    for (size_t e : {size_t{36}, size_t{42}}) {
        double darkest = at((s[e + 1] + s[e + 2] + s[e + 4] + s[e + 5]) / 4);
        for (size_t k = 0; k < 6; ++k) darkest = std::min(darkest, at(s[e + k]));
        eyes += darkest / 2;
    }
    double ref = 0;
    for (int i : {27, 28, 29, 30}) ref += at(s[static_cast<size_t>(i)]) / 6;
    ref += at((s[2] + s[31]) / 2) / 6 + at((s[14] + s[35]) / 2) / 6;
    return (ref - eyes) / std::max(ref, 1.0);
}

// Payload (version 1), little-endian:
//   u16 canonical, margin, cells, bins, stages, weight bits (8 or 16), passes
//   f32 x 136 mean shape (box units, x y interleaved)
//   per stage: f32 cell, u16 modes, f32 x modes x 136 basis, f32 x modes bias,
//              f32 x modes weight scales, int8/int16 x descriptor x modes weights (row-major)
std::vector<uint8_t> LandmarkDetector::toBytes() const {
    ByteWriter w;
    w.u16(static_cast<uint16_t>(canonical_));
    w.u16(static_cast<uint16_t>(margin_));
    w.u16(static_cast<uint16_t>(cells_));
    w.u16(static_cast<uint16_t>(bins_));
    w.u16(static_cast<uint16_t>(stages_.size()));
    w.u16(static_cast<uint16_t>(weightBits_));
    w.u16(static_cast<uint16_t>(passes_));
    for (float v : mean_) w.f32(v);
    const int d = descriptorSize();
    const float qmax = weightBits_ == 8 ? 127.0f : 32767.0f;
    for (const Stage& s : stages_) {
        w.f32(s.cell);
        w.u16(static_cast<uint16_t>(s.modes));
        for (float v : s.basis) w.f32(v);
        for (float v : s.bias) w.f32(v);
        std::vector<float> scale(s.modes, 0.0f);
        for (int i = 0; i < d; ++i)
            for (int j = 0; j < s.modes; ++j)
                scale[j] =
                    std::max(scale[j], std::fabs(s.weights[static_cast<size_t>(i) * s.modes + j]));
        for (float& v : scale) {
            v = v > 0 ? v / qmax : 1.0f;
            w.f32(v);
        }
        for (int i = 0; i < d; ++i)
            for (int j = 0; j < s.modes; ++j) {
                const long q =
                    std::lround(s.weights[static_cast<size_t>(i) * s.modes + j] / scale[j]);
                if (weightBits_ == 8)
                    w.u8(static_cast<uint8_t>(static_cast<int8_t>(std::clamp(q, -127L, 127L))));
                else
                    w.i16(static_cast<int16_t>(std::clamp(q, -32767L, 32767L)));
            }
    }
    return w.bytes();
}

Result<LandmarkDetector> LandmarkDetector::fromBytes(std::span<const uint8_t> payload,
                                                     const std::string& name) {
    ByteReader r(payload);
    LandmarkDetector m;
    m.canonical_ = r.read<uint16_t>();
    m.margin_ = r.read<uint16_t>();
    m.cells_ = r.read<uint16_t>();
    m.bins_ = r.read<uint16_t>();
    const int stages = r.read<uint16_t>();
    m.weightBits_ = r.read<uint16_t>();
    m.passes_ = r.read<uint16_t>();
    if (!r.ok()) return fail(name + ": landmark model header truncated");
    if (m.canonical_ < 24 || m.canonical_ > 160 || m.margin_ < 4 || m.margin_ > 64 ||
        m.cells_ < 1 || m.cells_ > kMaxCells || m.bins_ < 4 || m.bins_ > kMaxBins || stages < 1 ||
        stages > 10 || (m.weightBits_ != 8 && m.weightBits_ != 16) || m.passes_ < 1 ||
        m.passes_ > 3)
        return fail(name + ": landmark model header is implausible (crop " +
                    std::to_string(m.canonical_) + ", cells " + std::to_string(m.cells_) +
                    ", bins " + std::to_string(m.bins_) + ", stages " + std::to_string(stages) +
                    ")");
    m.mean_.resize(kCoords);
    for (float& v : m.mean_) v = r.read<float>();
    const int d = m.descriptorSize();
    const float span = static_cast<float>(m.margin_) / static_cast<float>(m.canonical_);
    for (int s = 0; s < stages; ++s) {
        Stage st;
        st.cell = r.read<float>();
        st.modes = r.read<uint16_t>();
        if (!r.ok()) return fail(name + ": landmark model truncated in stage " + std::to_string(s));
        if (!(st.cell >= 0.5f && st.cell <= 64.0f) || st.modes < 1 || st.modes > kCoords)
            return fail(name + ": landmark stage " + std::to_string(s) + " is implausible (cell " +
                        std::to_string(st.cell) + ", modes " + std::to_string(st.modes) + ")");
        const size_t need = static_cast<size_t>(st.modes) * (kCoords + 2) * 4 +
                            static_cast<size_t>(d) * st.modes * (m.weightBits_ / 8);
        if (r.remaining() < need)
            return fail(name + ": landmark model truncated in stage " + std::to_string(s));
        st.basis.resize(static_cast<size_t>(st.modes) * kCoords);
        for (float& v : st.basis) v = r.read<float>();
        st.bias.resize(st.modes);
        for (float& v : st.bias) v = r.read<float>();
        std::vector<float> scale(st.modes);
        for (float& v : scale) {
            v = r.read<float>();
            if (!std::isfinite(v) || v <= 0 || v > 1e3f)
                return fail(name + ": landmark stage " + std::to_string(s) +
                            " has a bad weight scale");
        }
        st.weights.resize(static_cast<size_t>(d) * st.modes);
        for (int i = 0; i < d; ++i)
            for (int j = 0; j < st.modes; ++j) {
                const float q = m.weightBits_ == 8
                                    ? static_cast<float>(static_cast<int8_t>(r.read<uint8_t>()))
                                    : static_cast<float>(r.read<int16_t>());
                st.weights[static_cast<size_t>(i) * st.modes + j] = q * scale[j];
            }
        for (float v : st.basis)
            if (!std::isfinite(v) || std::fabs(v) > 1.001f)
                return fail(name + ": landmark stage " + std::to_string(s) +
                            " has a bad shape basis");
        for (float v : st.bias)
            if (!std::isfinite(v) || std::fabs(v) > 10.0f)
                return fail(name + ": landmark stage " + std::to_string(s) + " has a bad bias");
        m.stages_.push_back(std::move(st));
    }
    if (!r.ok()) return fail(name + ": landmark model truncated");
    if (r.remaining() != 0)
        return fail(name + ": landmark model has " + std::to_string(r.remaining()) +
                    " unexpected trailing bytes");
    for (float v : m.mean_)
        if (!std::isfinite(v) || v < -span || v > 1 + span)
            return fail(name + ": landmark mean shape is implausible");
    m.allocateScratch();
    return m;
}

Result<LandmarkDetector> LandmarkDetector::load(const std::string& path) {
    auto payload = readAssetFile(path, kKind, kVersion);
    if (!payload) return fail(payload.error());
    return fromBytes(*payload, path);
}

Status LandmarkDetector::save(const std::string& path) const {
    if (!loaded()) return fail(path + ": no landmark model to save");
    return writeAssetFile(path, kKind, kVersion, toBytes());
}

}  // namespace am::vision
