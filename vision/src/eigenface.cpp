#include "vision/eigenface.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "asset_file.h"

namespace am::vision {

// The header spells the kind as a number so that it needs no asset_file.h.
static_assert(Eigenfaces::kKind == fourcc('E', 'I', 'G', 'F'));

void IntegralImage::compute(GrayView image) {
    width_ = image.width();
    height_ = image.height();
    const size_t stride = static_cast<size_t>(width_) + 1;
    const size_t need = stride * (static_cast<size_t>(height_) + 1);
    if (table_.size() < need) table_.resize(need);
    std::fill_n(table_.begin(), stride, 0u);
    for (int y = 0; y < height_; ++y) {
        const uint8_t* src = image.row(y);
        const uint32_t* above = table_.data() + static_cast<size_t>(y) * stride;
        uint32_t* out = table_.data() + static_cast<size_t>(y + 1) * stride;
        out[0] = 0;
        uint32_t rowSum = 0;
        for (int x = 0; x < width_; ++x) {
            rowSum += src[x];
            out[x + 1] = above[x + 1] + rowSum;
        }
    }
}

uint32_t IntegralImage::sum(int x0, int y0, int x1, int y1) const {
    x0 = std::clamp(x0, 0, width_);
    x1 = std::clamp(x1, 0, width_);
    y0 = std::clamp(y0, 0, height_);
    y1 = std::clamp(y1, 0, height_);
    if (x1 <= x0 || y1 <= y0) return 0;
    const size_t stride = static_cast<size_t>(width_) + 1;
    const uint32_t* t = table_.data();
    return t[y1 * stride + x1] - t[y0 * stride + x1] - t[y1 * stride + x0] + t[y0 * stride + x0];
}

void samplePatch(const IntegralImage& integral, const BoxF& box, int size, std::span<float> out) {
    const float cw = box.w / static_cast<float>(size), ch = box.h / static_cast<float>(size);
    const int W = integral.width(), H = integral.height();
    for (int j = 0; j < size; ++j) {
        int y0 = static_cast<int>(std::lround(box.y + ch * j));
        int y1 = static_cast<int>(std::lround(box.y + ch * (j + 1)));
        y0 = std::clamp(y0, 0, H - 1);
        y1 = std::clamp(std::max(y1, y0 + 1), 1, H);
        for (int i = 0; i < size; ++i) {
            int x0 = static_cast<int>(std::lround(box.x + cw * i));
            int x1 = static_cast<int>(std::lround(box.x + cw * (i + 1)));
            x0 = std::clamp(x0, 0, W - 1);
            x1 = std::clamp(std::max(x1, x0 + 1), 1, W);
            const float area = static_cast<float>((x1 - x0) * (y1 - y0));
            out[static_cast<size_t>(j) * size + i] =
                static_cast<float>(integral.sum(x0, y0, x1, y1)) / area;
        }
    }
}

float normalisePatch(std::span<float> patch) {
    const size_t n = patch.size();
    double s = 0, s2 = 0;
    for (float v : patch) {
        s += v;
        s2 += static_cast<double>(v) * v;
    }
    const double mean = s / static_cast<double>(n);
    const double var = std::max(0.0, s2 / static_cast<double>(n) - mean * mean);
    const double sd = std::sqrt(var);
    if (sd < 1e-6) {
        std::fill(patch.begin(), patch.end(), 0.0f);
        return 0;
    }
    const float m = static_cast<float>(mean), inv = static_cast<float>(1.0 / sd);
    for (float& v : patch) v = (v - m) * inv;
    return static_cast<float>(sd);
}

float preparePatch(std::span<float> patch, int size, uint16_t flags) {
    const size_t n = patch.size();
    if (n != static_cast<size_t>(size) * size || n == 0) return 0;
    // Inside mask: the ellipse inscribed in the patch, or everything.
    auto insideAt = [&](int i) {
        if (!(flags & kPatchEllipse)) return true;
        const float r = 0.5f * static_cast<float>(size);
        const float dx = (static_cast<float>(i % size) + 0.5f - r) / r;
        const float dy = (static_cast<float>(i / size) + 0.5f - r) / r;
        return dx * dx + dy * dy <= 1.0f;
    };
    double s = 0, s2 = 0;
    int count = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!insideAt(static_cast<int>(i))) continue;
        s += patch[i];
        s2 += static_cast<double>(patch[i]) * patch[i];
        ++count;
    }
    if (count == 0) return 0;
    const double mean0 = s / count;
    const float sd0 = static_cast<float>(std::sqrt(std::max(0.0, s2 / count - mean0 * mean0)));
    if (sd0 < 1e-6f) {
        std::fill(patch.begin(), patch.end(), 0.0f);
        return 0;
    }
    if (flags & kPatchPlane) {
        // Side light is a brightness ramp across the face; remove the best-fitting plane
        // (on the inside pixels; the grid is symmetric, so the three terms decouple).
        double sx = 0, sy = 0, sxx = 0, syy = 0;
        const float c = 0.5f * static_cast<float>(size - 1);
        for (size_t i = 0; i < n; ++i) {
            if (!insideAt(static_cast<int>(i))) continue;
            const double dx = static_cast<double>(i % size) - c,
                         dy = static_cast<double>(i / size) - c;
            const double d = patch[i] - mean0;
            sx += dx * d;
            sy += dy * d;
            sxx += dx * dx;
            syy += dy * dy;
        }
        const float bx = sxx > 0 ? static_cast<float>(sx / sxx) : 0.0f;
        const float by = syy > 0 ? static_cast<float>(sy / syy) : 0.0f;
        for (size_t i = 0; i < n; ++i)
            patch[i] -=
                bx * (static_cast<float>(i % size) - c) + by * (static_cast<float>(i / size) - c);
    }
    if (flags & kPatchEqualise) {
        // Equalise on 256 grey levels: each pixel becomes its cumulative share.
        int hist[256] = {};
        for (size_t i = 0; i < n; ++i)
            if (insideAt(static_cast<int>(i)))
                ++hist[std::clamp(static_cast<int>(patch[i]), 0, 255)];
        float cdf[256];
        int acc = 0;
        for (int v = 0; v < 256; ++v) {
            cdf[v] = (static_cast<float>(acc) + 0.5f * static_cast<float>(hist[v])) /
                     static_cast<float>(count);
            acc += hist[v];
        }
        for (size_t i = 0; i < n; ++i)
            patch[i] = cdf[std::clamp(static_cast<int>(patch[i]), 0, 255)];
    }
    s = 0;
    s2 = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!insideAt(static_cast<int>(i))) continue;
        s += patch[i];
        s2 += static_cast<double>(patch[i]) * patch[i];
    }
    const double mean = s / count;
    const double sd = std::sqrt(std::max(0.0, s2 / count - mean * mean));
    if (sd < 1e-9) {
        std::fill(patch.begin(), patch.end(), 0.0f);
        return 0;
    }
    // Unit energy per pixel over the whole patch (so DFFS stays a share of n).
    const float scale = static_cast<float>(std::sqrt(static_cast<double>(n) / count) / sd);
    for (size_t i = 0; i < n; ++i)
        patch[i] =
            insideAt(static_cast<int>(i)) ? (patch[i] - static_cast<float>(mean)) * scale : 0.0f;
    return sd0;
}

EigenScore Eigenfaces::score(std::span<const float> patch, int k, std::span<float> weights) const {
    EigenScore out;
    const int n = pixels();
    k = std::clamp(k, 0, count_);
    if (static_cast<int>(patch.size()) != n || static_cast<int>(weights.size()) < k) return out;
    // Centre on the mean face; energy of the centred patch.
    float energy = 0;
    const float* p = patch.data();
    const float* mu = mean_.data();
    for (int i = 0; i < n; ++i) {
        const float d = p[i] - mu[i];
        energy += d * d;
    }
    using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    Eigen::Map<const RowMat> B(basis_.data(), k, n);
    Eigen::Map<const Eigen::VectorXf> x(p, n), m(mu, n);
    Eigen::Map<Eigen::VectorXf> w(weights.data(), k);
    w.noalias() = B * x - B * m;
    const float explained = w.squaredNorm();
    out.dffs = std::clamp((energy - explained) / static_cast<float>(n), 0.0f, 1.0f);
    float maha = 0;
    for (int i = 0; i < k; ++i) maha += weights[i] * weights[i] / std::max(eigenvalues_[i], 1e-6f);
    out.mahalanobis = k > 0 ? maha / static_cast<float>(k) : 0.0f;
    // Nearest template in the first k coordinates.
    const int t = templateCount();
    float best = std::numeric_limits<float>::max();
    for (int j = 0; j < t; ++j) {
        const float* tw = templates_.data() + static_cast<size_t>(j) * count_;
        float d = 0;
        for (int i = 0; i < k; ++i) {
            const float e = weights[i] - tw[i];
            d += e * e;
        }
        best = std::min(best, d);
    }
    out.templateDist = t > 0 ? std::sqrt(best / static_cast<float>(n)) : 0.0f;
    return out;
}

// Payload v1: u16 size, u16 count, u16 templates, u16 patch flags (PatchFlags);
// inner box: 4 f32 (x, y, w, h fractions of the face box);
// mean: pixels f32; eigenvalues: count f32; per eigenface: f32 scale then pixels i16
// (value = i16 * scale); templates: templates * count f32.
std::vector<uint8_t> Eigenfaces::toBytes() const {
    ByteWriter w;
    const int n = pixels();
    w.u16(static_cast<uint16_t>(size_));
    w.u16(static_cast<uint16_t>(count_));
    w.u16(static_cast<uint16_t>(templateCount()));
    w.u16(flags_);
    w.f32(inner_.x);
    w.f32(inner_.y);
    w.f32(inner_.w);
    w.f32(inner_.h);
    for (float v : mean_) w.f32(v);
    for (float v : eigenvalues_) w.f32(v);
    for (int c = 0; c < count_; ++c) {
        const float* b = basis_.data() + static_cast<size_t>(c) * n;
        float maxAbs = 0;
        for (int i = 0; i < n; ++i) maxAbs = std::max(maxAbs, std::fabs(b[i]));
        const float scale = maxAbs > 0 ? maxAbs / 32767.0f : 1.0f;
        w.f32(scale);
        for (int i = 0; i < n; ++i)
            w.i16(static_cast<int16_t>(std::clamp(std::lround(b[i] / scale), -32767L, 32767L)));
    }
    for (float v : templates_) w.f32(v);
    return w.bytes();
}

Result<Eigenfaces> Eigenfaces::fromBytes(std::span<const uint8_t> payload,
                                         const std::string& name) {
    ByteReader r(payload);
    Eigenfaces e;
    e.size_ = r.read<uint16_t>();
    e.count_ = r.read<uint16_t>();
    const int templates = r.read<uint16_t>();
    e.flags_ = r.read<uint16_t>();
    e.inner_.x = r.read<float>();
    e.inner_.y = r.read<float>();
    e.inner_.w = r.read<float>();
    e.inner_.h = r.read<float>();
    if (!r.ok()) return fail(name + ": eigenface header truncated");
    if (e.size_ < 8 || e.size_ > 128 || e.count_ < 1 || e.count_ > e.size_ * e.size_ ||
        (e.flags_ & ~(kPatchEllipse | kPatchEqualise | kPatchPlane)) != 0 ||
        !(e.inner_.w > 0.05f) || !(e.inner_.h > 0.05f) || !(e.inner_.w <= 2.0f) ||
        !(e.inner_.h <= 2.0f) || !(std::fabs(e.inner_.x) <= 1.0f) ||
        !(std::fabs(e.inner_.y) <= 1.0f))
        return fail(name + ": eigenface header is implausible (size " + std::to_string(e.size_) +
                    ", count " + std::to_string(e.count_) + ")");
    const int n = e.pixels();
    const size_t expect = static_cast<size_t>(n) * 4 + static_cast<size_t>(e.count_) * 4 +
                          static_cast<size_t>(e.count_) * (4 + static_cast<size_t>(n) * 2) +
                          static_cast<size_t>(templates) * e.count_ * 4;
    if (r.remaining() != expect)
        return fail(name + ": eigenface payload has " + std::to_string(r.remaining()) +
                    " bytes after the header, expected " + std::to_string(expect));
    e.mean_.resize(n);
    for (float& v : e.mean_) v = r.read<float>();
    e.eigenvalues_.resize(e.count_);
    for (float& v : e.eigenvalues_) v = r.read<float>();
    e.basis_.resize(static_cast<size_t>(e.count_) * n);
    for (int c = 0; c < e.count_; ++c) {
        const float scale = r.read<float>();
        if (!std::isfinite(scale) || scale <= 0 || scale > 1)
            return fail(name + ": eigenface " + std::to_string(c) + " has a bad scale");
        float* b = e.basis_.data() + static_cast<size_t>(c) * n;
        for (int i = 0; i < n; ++i) b[i] = static_cast<float>(r.read<int16_t>()) * scale;
    }
    e.templates_.resize(static_cast<size_t>(templates) * e.count_);
    for (float& v : e.templates_) v = r.read<float>();
    if (!r.ok()) return fail(name + ": eigenface payload truncated");
    for (float v : e.mean_)
        if (!std::isfinite(v)) return fail(name + ": eigenface mean has a non-finite value");
    for (float v : e.eigenvalues_)
        if (!std::isfinite(v) || v < 0) return fail(name + ": eigenface eigenvalue is not finite");
    for (float v : e.templates_)
        if (!std::isfinite(v)) return fail(name + ": eigenface template has a non-finite value");
    return e;
}

Result<Eigenfaces> Eigenfaces::load(const std::string& path) {
    auto payload = readAssetFile(path, kKind, kVersion);
    if (!payload) return fail(payload.error());
    return fromBytes(*payload, path);
}

Status Eigenfaces::save(const std::string& path) const {
    return writeAssetFile(path, kKind, kVersion, toBytes());
}

}  // namespace am::vision
