// Facial landmarks at detection (METHOD.md section 4): the 68 iBUG points
// of one face inside its face box, from which the 17 feature points of core/features.h are
// taken (kFeatureFromIbug68).
//
// Method (details and the measured accuracy in landmarks.cpp and assets/README-vision.md):
// a supervised-descent cascade. The face box (with a margin) is resampled into a small
// canonical grey crop; the shape lives in box units ((x - box.x) / box.w, likewise y) and
// starts as the training mean shape. Each stage computes a gradient-orientation histogram
// around every current point of the crop, concatenates them and adds a linear (ridge
// regression) update, regressed onto the stage's few main shape-update directions.
//
//   auto lm = LandmarkDetector::load("assets/landmarks.bin");
//   Shape68 shape;
//   if (lm->fit(grey, faceBox, shape)) { auto features = featurePoints(shape); ... }
//
// The model is an "LM68" vision asset (asset_file.h), trained by trainLandmarks
// (`avatar-tool train-landmarks`). One detector is used by one thread at a time: fit()
// works in scratch buffers owned by the detector.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/image.h"
#include "core/result.h"
#include "vision/skin_labels.h"
#include "vision/track_result.h"

namespace am::vision {

using Shape68 = std::array<Eigen::Vector2f, 68>;

// The 17 feature points (core/features.h order) of a 68-point shape: each the mean of its
// one or two iBUG points.
std::array<Eigen::Vector2f, kFeatureCount> featurePoints(const Shape68& shape);

// The iBUG point that point i becomes in the horizontally mirrored face (the subject's right
// eye corner 36 becomes the left one, 45, and so on). An involution.
inline constexpr std::array<int, 68> kIbug68Mirror = {
    16, 15, 14, 13, 12, 11, 10, 9,  8,  7,  6,  5,  4, 3, 2, 1, 0,  // jaw
    26, 25, 24, 23, 22, 21, 20, 19, 18, 17,                         // brows
    27, 28, 29, 30, 35, 34, 33, 32, 31,                             // nose
    45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40,                 // eyes
    54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55,                 // outer lips
    64, 63, 62, 61, 60, 67, 66, 65,                                 // inner lips
};

// Normalised mean point error: the mean distance between two shapes' points in `points`
// (all 68 when empty) divided by the distance between the truth's outer eye corners (36 and
// 45), the usual "inter-ocular" NME of the 300-W benchmark.
float landmarkNme(const Shape68& estimate, const Shape68& truth, std::span<const int> points = {});

// The bounding box of a shape's points (the box convention of the face detector and of the
// training data), rounded outwards to whole pixels.
Box shapeBox(const Shape68& shape);

// (mean grey of the nose ridge and cheeks - grey of the eyes) / the former, each point a 3x3
// mean of `grey`, each eye's grey its darkest of its six contour points and its centre: how
// much darker the fitted eyes are than the skin beside them, whatever the skin's tone (a mean
// over the eye counts its white, brighter than dark skin). On the 20 labelled faces of
// tests/data/faces, at their labelled points: 0.234 and up on the 8 faces at least 48 px wide,
// down to 0.090 on the smaller ones (tests/vision/test_tracker.cpp).
double eyeContrast(GrayView grey, const Shape68& shape);

// Training (avatar-tool train-landmarks). Every labelled face with 68 points is used; each
// gives `perturbations` training samples per copy (the face, and its mirror image when
// `mirror`), each from its 68-landmark box moved by up to +-shift of the box size, scaled by
// 1 +- scale (and the aspect by 1 +- aspect) and rotated by up to +-rotateDeg, as a face
// detector's box would be. Deterministic for a given seed.
struct LandmarkTrainParams {
    int stages = 5;          // cascade stages, 1..10
    int perturbations = 40;  // samples per face copy, 1..1000
    bool mirror = true;
    float shift = 0.15f;      // 0..0.5
    float scale = 0.15f;      // 0..0.5
    float aspect = 0.05f;     // 0..0.3
    float rotateDeg = 20.0f;  // 0..45
    int modes = 24;           // shape-update directions each stage regresses, 1..136
    float ridge = 0.05f;      // ridge weight per sample (lambda = ridge * samples), 1e-6..10
    // Descriptor: crop of (canonical + 2 margin)^2 px, the box being canonical^2; around
    // each point cells x cells histograms of `bins` signed gradient orientations, each cell
    // cellFirst px wide at the first stage shrinking linearly to cellLast at the last.
    int canonical = 64;       // 24..160
    int margin = 16;          // 4..64
    int cells = 3;            // 1..4
    int bins = 8;             // 4..16
    float cellFirst = 14.0f;  // canonical px, 1..32
    float cellLast = 4.0f;    // 1..32
    // fit() runs the cascade this many times, each pass from the bounding box of the previous
    // pass's points (1..3).
    int passes = 2;
    int weightBits = 8;  // stored weight width, 8 or 16 (one float scale per mode)
    uint32_t seed = 1;
    bool verbose = false;  // print the training error per stage on stdout
};

// Fails naming the first field outside its range and the range:
// "train-landmarks: stages 0 outside 1..10".
Status validate(const LandmarkTrainParams& params);

class LandmarkDetector;
Result<LandmarkDetector> trainLandmarks(const std::vector<LabelledImage>& images,
                                        const LandmarkTrainParams& params);

class LandmarkDetector {
public:
    static constexpr uint32_t kKind = 0x3836'4D4C;  // fourcc('L', 'M', '6', '8')
    static constexpr uint32_t kVersion = 1;

    LandmarkDetector() = default;

    // Reads a trained model (avatar-tool train-landmarks; assets/landmarks.bin). A missing,
    // truncated or mismatched file fails with one line naming it and the reason.
    static Result<LandmarkDetector> load(const std::string& path);
    static Result<LandmarkDetector> fromBytes(std::span<const uint8_t> payload,
                                              const std::string& name);
    std::vector<uint8_t> toBytes() const;
    Status save(const std::string& path) const;

    // Fits the 68 points of the face in `face` (roughly the box of its 68 landmarks, jaw to
    // jaw and brows to chin, as the face detector and Tracker::fitToSkin give it) of a grey
    // image. Fails on an empty box or one mostly outside the image. Allocates nothing.
    Status fit(GrayView grey, const Box& face, Shape68& out);

    // How far one more fit, started from the bounding box of `fitted` (a fit()'s result), moves
    // the points: their RMS displacement over the box width; the new fit is left in `refit`.
    // A face is nearly a fixed point of the cascade and a face-like patch of background is
    // not: on the colour photos of tests/data/faces, faces drift 0.001-0.007 (a turned face
    // with glasses 0.18), the detector's false windows 0.04-0.35 (the face detector's grey
    // path, DetectorParams::grayMaxDrift). Infinity when the box cannot be fitted.
    float fixedPointDrift(GrayView grey, const Shape68& fitted, Shape68& refit);

    // The starting shape of fit(): the training mean shape placed in `face`.
    Shape68 meanShapeIn(const Box& face) const;

    bool loaded() const;
    int stages() const { return static_cast<int>(stages_.size()); }

private:
    friend class LandmarkTrainer;  // trainLandmarks' steps (landmark_training.cpp)
    // The canonical crop <-> image mapping: image = a * crop + t (crop pixel centres at
    // integer coordinates; box units u give crop margin_ + canonical_ * u).
    struct Frame {
        Eigen::Matrix2f a = Eigen::Matrix2f::Identity();
        Eigen::Vector2f t = Eigen::Vector2f::Zero();
    };
    struct Stage {
        float cell = 6;  // cell width, crop px
        // update (box units, 136) = basis^T * (weights^T * descriptor + bias)
        std::vector<float> weights;  // descriptorSize() x modes, row-major
        std::vector<float> bias;     // modes
        std::vector<float> basis;    // modes x 136, row-major, orthonormal rows
        int modes = 0;
    };

    int cropSize() const { return canonical_ + 2 * margin_; }
    int descriptorSize() const { return 68 * cells_ * cells_ * bins_; }
    void allocateScratch();
    // Resamples the crop through `frame` into crop_ (area-averaged when shrinking), then
    // gradient orientation channels and their integral images.
    bool prepareCrop(GrayView grey, const Frame& frame);
    // Descriptor of the current shape (box units) with cells `cell` px wide into out.
    void describe(std::span<const float> shape, float cell, std::span<float> out);
    // One stage update of shape (136, box units).
    void applyStage(const Stage& stage, std::span<const float> descriptor, std::span<float> shape);

    int canonical_ = 0, margin_ = 0, cells_ = 0, bins_ = 0, weightBits_ = 8, passes_ = 1;
    std::vector<float> mean_;  // 136, box units
    std::vector<Stage> stages_;
    // Scratch (sized at load; fit() never resizes).
    std::vector<uint8_t> shrunk_;       // area-averaged region of the image
    std::vector<uint32_t> columnSums_;  // one block row's column sums, for shrunk_
    std::vector<uint8_t> crop_;         // cropSize()^2
    std::vector<float> integral_;       // (cropSize() + 1)^2 x bins_, channel-interleaved
    std::vector<float> descriptor_;     // descriptorSize()
    std::vector<float> modes_;          // largest stage's modes
    std::vector<float> shape_;          // 136
    std::vector<float> rawNorm_;        // 68
};

}  // namespace am::vision
