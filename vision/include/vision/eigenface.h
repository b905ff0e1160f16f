// Eigenface face / non-face verification (METHOD.md section 1.2).
//
// A candidate box is resampled to size x size (area averaging through an integral image),
// normalised to zero mean and unit variance, and projected on the first K eigenfaces.
// Two distances decide: the distance from face space (DFFS, the share of the patch's
// energy the K eigenfaces do not explain, 0..1) and the distance to the template weights
// (Euclidean, as the slides' Distance(w_P, w_T), to the nearest of a few template weight
// vectors clustered from the training faces, divided by sqrt(size * size)).
//
// The basis is trained offline by `avatar-tool train-eigenfaces` (PCA through the small
// Gram matrix) and stored as an "EIGF" asset: mean face as float, eigenfaces as int16
// with one scale per vector, eigenvalues and templates as float.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/result.h"

namespace am::vision {

// Summed-area table of a grey image, (w + 1) x (h + 1) uint32 entries.
class IntegralImage {
public:
    // Does not allocate once it has held an image at least this large.
    void compute(GrayView image);
    int width() const { return width_; }
    int height() const { return height_; }
    // Sum over [x0, x1) x [y0, y1), clipped to the image.
    uint32_t sum(int x0, int y0, int x1, int y1) const;

private:
    std::vector<uint32_t> table_;
    int width_ = 0, height_ = 0;
};

// A box in (possibly fractional) pixels.
struct BoxF {
    float x = 0, y = 0, w = 0, h = 0;
};

// Area-averages `box` of the integrated image into size x size cells (each cell covers at
// least one pixel). out.size() must be size * size.
void samplePatch(const IntegralImage& integral, const BoxF& box, int size, std::span<float> out);
// Zero mean, unit variance in place; returns the standard deviation before (0: flat).
float normalisePatch(std::span<float> patch);

// How a sampled patch is normalised before projection; stored in the asset, so training and
// detection always agree.
enum PatchFlags : uint16_t {
    kPatchEllipse = 1,   // only the ellipse inscribed in the box counts (corners hold background)
    kPatchEqualise = 2,  // histogram-equalise the (ellipse) pixels before mean / contrast
    kPatchPlane = 4,     // subtract the least-squares plane a + b x + c y (a lighting gradient)
};
// Applies `flags` then normalisePatch (on the ellipse pixels; the others become 0). Returns
// the grey-level standard deviation of the patch before normalising (0: flat).
float preparePatch(std::span<float> patch, int size, uint16_t flags);

struct EigenScore {
    float dffs = 1;             // residual energy share, 0 (in face space) .. 1
    float templateDist = 1e9f;  // to the nearest template, / sqrt(size*size)
    float mahalanobis = 1e9f;   // distance in face space, (1/k) sum w_i^2 / lambda_i (~1 for faces)
};

class Eigenfaces {
public:
    static constexpr uint32_t kKind = 0x4647'4945;  // fourcc('E', 'I', 'G', 'F')
    static constexpr uint32_t kVersion = 1;

    Eigenfaces() = default;

    // k eigenfaces (clamped to faces - 1), `templates` k-means centres of the weights.
    // faces: patches prepared with preparePatch(..., flags).
    static Result<Eigenfaces> train(const std::vector<std::vector<float>>& faces, int size, int k,
                                    int templates, uint16_t flags, const BoxF& inner);

    static Result<Eigenfaces> fromBytes(std::span<const uint8_t> payload, const std::string& name);
    static Result<Eigenfaces> load(const std::string& path);
    std::vector<uint8_t> toBytes() const;
    Status save(const std::string& path) const;

    int size() const { return size_; }
    uint16_t flags() const { return flags_; }
    // The part of a face box that is resampled into the patch, as fractions of the box
    // (x, y, w, h): the inner face, without the jaw outline and the background around it.
    const BoxF& inner() const { return inner_; }
    BoxF innerOf(const BoxF& face) const {
        return {face.x + inner_.x * face.w, face.y + inner_.y * face.h, inner_.w * face.w,
                inner_.h * face.h};
    }
    // preparePatch with this basis's flags.
    float prepare(std::span<float> patch) const { return preparePatch(patch, size_, flags_); }
    int pixels() const { return size_ * size_; }
    int count() const { return count_; }
    int templateCount() const { return static_cast<int>(templates_.size() / std::max(count_, 1)); }
    std::span<const float> mean() const { return mean_; }
    std::span<const float> eigenvalues() const { return eigenvalues_; }
    // Eigenface i, pixels() floats (unit norm).
    std::span<const float> basis(int i) const {
        return std::span<const float>(basis_).subspan(static_cast<size_t>(i) * pixels(), pixels());
    }

    // Scores a normalised patch with the first k eigenfaces (k <= count()). weights must
    // hold at least k floats; it receives the projection. Does not allocate.
    EigenScore score(std::span<const float> patch, int k, std::span<float> weights) const;

private:
    int size_ = 0, count_ = 0;
    uint16_t flags_ = 0;
    BoxF inner_{0, 0, 1, 1};
    std::vector<float> mean_;         // pixels()
    std::vector<float> basis_;        // count_ x pixels(), row-major, unit rows
    std::vector<float> eigenvalues_;  // count_
    std::vector<float> templates_;    // templateCount() x count_
};

}  // namespace am::vision
