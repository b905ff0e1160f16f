// The landmark cascade's training (trainLandmarks, avatar-tool train-landmarks): the data and
// the regressors as landmarks.cpp's header describes them. Apart from the fit so that the
// firmware, which only fits, does not link it.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "core/image_io.h"
#include "landmark_layout.h"
#include "param_table.h"
#include "vision/landmarks.h"

namespace am::vision {
namespace {

// Deterministic uniform in [-1, 1] (std:: distributions differ between library versions).
struct Rng {
    uint64_t state;
    explicit Rng(uint32_t seed) : state(0x9E3779B97F4A7C15ull ^ seed) {}
    uint32_t next() {  // splitmix64
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return static_cast<uint32_t>((z ^ (z >> 31)) >> 32);
    }
    float symmetric() { return static_cast<float>(next() >> 8) * (2.0f / 16777216.0f) - 1.0f; }
};

}  // namespace

namespace {

struct TrainFace {
    int image;                          // index into the loaded images
    std::array<float, kCoords> points;  // image pixels
};

}  // namespace

namespace {

using TP = LandmarkTrainParams;
// The ranges of LandmarkTrainParams (landmarks.h).
constexpr ParamRange<TP> kTrainRanges[] = {
    {"stages", &TP::stages, 1, 10},         {"perturbations", &TP::perturbations, 1, 1000},
    {"shift", &TP::shift, 0, 0.5},          {"scale", &TP::scale, 0, 0.5},
    {"aspect", &TP::aspect, 0, 0.3},        {"rotateDeg", &TP::rotateDeg, 0, 45},
    {"modes", &TP::modes, 1, kCoords},      {"ridge", &TP::ridge, 1e-6, 10},
    {"canonical", &TP::canonical, 24, 160}, {"margin", &TP::margin, 4, 64},
    {"cells", &TP::cells, 1, kMaxCells},    {"bins", &TP::bins, 4, kMaxBins},
    {"cellFirst", &TP::cellFirst, 1, 32},   {"cellLast", &TP::cellLast, 1, 32},
    {"passes", &TP::passes, 1, 3},          {"weightBits", &TP::weightBits, 8, 16},
};

}  // namespace

Status validate(const LandmarkTrainParams& params) {
    if (Status st = checkRanges<TP>("train-landmarks", params, kTrainRanges); !st) return st;
    if (params.weightBits != 8 && params.weightBits != 16)
        return fail("train-landmarks: weightBits " + std::to_string(params.weightBits) +
                    " is neither 8 nor 16");
    return {};
}

namespace {

// The landmarks' bounding box in image pixels.
struct PointBox {
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
};
PointBox pointBox(const TrainFace& f) {
    PointBox b;
    for (int n = 0; n < kPoints; ++n) {
        b.x0 = std::min(b.x0, f.points[2 * n]);
        b.x1 = std::max(b.x1, f.points[2 * n]);
        b.y0 = std::min(b.y0, f.points[2 * n + 1]);
        b.y1 = std::max(b.y1, f.points[2 * n + 1]);
    }
    return b;
}

// Grey images and the faces with 68 points.
Status loadFaces(const std::vector<LabelledImage>& images, std::vector<GrayImage>& greys,
                 std::vector<TrainFace>& faces) {
    for (const LabelledImage& li : images) {
        bool any = false;
        for (const LabelledFace& f : li.faces) any = any || f.points.size() == kPoints;
        if (!any) continue;
        auto g = loadGray(li.path);
        if (!g) return fail("train-landmarks: " + g.error());
        greys.push_back(std::move(*g));
        for (const LabelledFace& f : li.faces) {
            if (f.points.size() != kPoints) continue;
            TrainFace t;
            t.image = static_cast<int>(greys.size()) - 1;
            for (int n = 0; n < kPoints; ++n) {
                t.points[2 * n] = f.points[n][0];
                t.points[2 * n + 1] = f.points[n][1];
            }
            faces.push_back(t);
        }
    }
    return {};
}

// Mean shape: every face (and mirror) in its own landmark box.
std::vector<float> meanShape(const std::vector<TrainFace>& faces, int copies) {
    std::vector<float> mean(kCoords, 0.0f);
    for (const TrainFace& f : faces) {
        const PointBox b = pointBox(f);
        const float w = std::max(1.0f, b.x1 - b.x0), h = std::max(1.0f, b.y1 - b.y0);
        for (int copy = 0; copy < copies; ++copy)
            for (int n = 0; n < kPoints; ++n) {
                const int dst = copy ? kIbug68Mirror[n] : n;
                float u = (f.points[2 * n] - b.x0) / w;
                if (copy) u = 1 - u;
                mean[2 * dst] += u;
                mean[2 * dst + 1] += (f.points[2 * n + 1] - b.y0) / h;
            }
    }
    for (float& v : mean) v /= static_cast<float>(faces.size() * copies);
    return mean;
}

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One stage's regression of the shape updates Y (samples x 136) on the descriptors X
// (samples x d): the updates' principal directions (uncentred: the mean update matters too)
// and a ridge regression of the update along each on the centred descriptors, the bias
// absorbing the means. Writes the stage's modes, basis, weights and bias.
template <class Stage>
Status regressStage(const RowMatrixXf& X, const Eigen::MatrixXd& Y, const LandmarkTrainParams& p,
                    Stage& st) {
    const int samples = static_cast<int>(X.rows()), d = static_cast<int>(X.cols());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pca(Y.transpose() * Y);
    if (pca.info() != Eigen::Success) return fail("train-landmarks: PCA of the targets failed");
    st.modes = p.modes;
    Eigen::MatrixXd B(st.modes, kCoords);
    for (int j = 0; j < st.modes; ++j)
        B.row(j) = pca.eigenvectors().col(kCoords - 1 - j).transpose();
    const Eigen::MatrixXd Ym = Y * B.transpose();  // samples x modes
    const Eigen::RowVectorXd mx = X.cast<double>().colwise().mean();
    const Eigen::RowVectorXd my = Ym.colwise().mean();
    Eigen::MatrixXf Xc = X;  // column-major for the products
    Xc.rowwise() -= mx.cast<float>();
    const Eigen::MatrixXd Yc = Ym.rowwise() - my;
    const double lambda = static_cast<double>(p.ridge) * samples;
    Eigen::MatrixXd Wd;
    if (samples < d) {  // dual: W = Xc^T (Xc Xc^T + lambda I)^-1 Yc
        Eigen::MatrixXd K = (Xc * Xc.transpose()).cast<double>();
        K.diagonal().array() += lambda;
        const Eigen::LLT<Eigen::MatrixXd> llt(K);
        if (llt.info() != Eigen::Success) return fail("train-landmarks: ridge system is singular");
        const Eigen::MatrixXf A = llt.solve(Yc).cast<float>();
        Wd = (Xc.transpose() * A).cast<double>();
    } else {
        Eigen::MatrixXd K = (Xc.transpose() * Xc).cast<double>();
        K.diagonal().array() += lambda;
        const Eigen::LLT<Eigen::MatrixXd> llt(K);
        if (llt.info() != Eigen::Success) return fail("train-landmarks: ridge system is singular");
        Wd = llt.solve((Xc.transpose() * Yc.cast<float>()).cast<double>());
    }
    const Eigen::RowVectorXd bias = my - mx * Wd;
    st.weights.resize(static_cast<size_t>(d) * st.modes);
    for (int i = 0; i < d; ++i)
        for (int j = 0; j < st.modes; ++j)
            st.weights[static_cast<size_t>(i) * st.modes + j] = static_cast<float>(Wd(i, j));
    st.bias.resize(st.modes);
    for (int j = 0; j < st.modes; ++j) st.bias[j] = static_cast<float>(bias[j]);
    st.basis.resize(static_cast<size_t>(st.modes) * kCoords);
    for (int j = 0; j < st.modes; ++j)
        for (int k = 0; k < kCoords; ++k)
            st.basis[static_cast<size_t>(j) * kCoords + k] = static_cast<float>(B(j, k));
    return {};
}

}  // namespace

// trainLandmarks' steps that need the detector's internals (its crop frames and stages).
class LandmarkTrainer {
public:
    // The training samples: a perturbed crop frame each (a detector's box, see
    // LandmarkTrainParams), its crop pixels (crops, c x c each) and the true shape in it
    // (truth); current starts at the mean shape.
    static Status makeSamples(LandmarkDetector& m, const LandmarkTrainParams& p,
                              const std::vector<GrayImage>& greys,
                              const std::vector<TrainFace>& faces, std::vector<uint8_t>& crops,
                              Eigen::MatrixXf& truth, Eigen::MatrixXf& current) {
        const int copies = p.mirror ? 2 : 1;
        const int c = m.cropSize();
        const float S = static_cast<float>(p.canonical), M = static_cast<float>(p.margin);
        Rng rng(p.seed);
        int si = 0;
        for (const TrainFace& f : faces) {
            const PointBox b = pointBox(f);
            // The box a detector would give, as fit() reads an integer box (left edge x - 0.5).
            const float bw = std::max(kMinBoxPx, b.x1 - b.x0),
                        bh = std::max(kMinBoxPx, b.y1 - b.y0);
            const Eigen::Vector2f centre(b.x0 - 0.5f + 0.5f * bw, b.y0 - 0.5f + 0.5f * bh);
            for (int copy = 0; copy < copies; ++copy)
                for (int k = 0; k < p.perturbations; ++k, ++si) {
                    const float s = 1 + p.scale * rng.symmetric();
                    const float asp = 1 + p.aspect * rng.symmetric();
                    const float dx = p.shift * rng.symmetric(), dy = p.shift * rng.symmetric();
                    const float th =
                        p.rotateDeg * std::numbers::pi_v<float> / 180.0f * rng.symmetric();
                    const float w = bw * s * asp, h = bh * s / asp;
                    Eigen::Matrix2f rot;
                    rot << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
                    LandmarkDetector::Frame fr;
                    fr.a = rot * Eigen::Vector2f(copy ? -w / S : w / S, h / S).asDiagonal();
                    const Eigen::Vector2f cc = centre + Eigen::Vector2f(dx * bw, dy * bh);
                    fr.t = cc - fr.a * Eigen::Vector2f(M + 0.5f * S, M + 0.5f * S);
                    if (!m.prepareCrop(greys[f.image].view(), fr))
                        return fail("train-landmarks: a face box lies outside its image");
                    std::copy(m.crop_.begin(), m.crop_.end(),
                              crops.begin() + static_cast<std::ptrdiff_t>(si) * c * c);
                    const Eigen::Matrix2f ainv = fr.a.inverse();
                    for (int n = 0; n < kPoints; ++n) {
                        const Eigen::Vector2f q =
                            ainv * (Eigen::Vector2f(f.points[2 * n], f.points[2 * n + 1]) - fr.t);
                        const int dst = copy ? kIbug68Mirror[n] : n;
                        truth(si, 2 * dst) = (q.x() - M) / S;
                        truth(si, 2 * dst + 1) = (q.y() - M) / S;
                    }
                    for (int i = 0; i < kCoords; ++i) current(si, i) = m.mean_[i];
                }
        }
        return {};
    }

    // The descriptors (rows of X) of every sample's current shape, with cells `cell` px wide.
    static void describeSamples(LandmarkDetector& m, const std::vector<uint8_t>& crops,
                                const Eigen::MatrixXf& current, float cell, RowMatrixXf& X) {
        const int c = m.cropSize(), d = m.descriptorSize();
        std::vector<float> row(kCoords);
        for (int i = 0; i < static_cast<int>(X.rows()); ++i) {
            // The crop_ -> integral_ part of prepareCrop for a stored crop: resample an
            // identity frame of the stored crop itself (exact: k = 1, integer sample positions).
            const GrayView view(crops.data() + static_cast<size_t>(i) * c * c, c, c, c);
            LandmarkDetector::Frame id;
            (void)m.prepareCrop(view, id);
            for (int k = 0; k < kCoords; ++k) row[k] = current(i, k);
            m.describe(row, cell, m.descriptor_);
            X.row(i) = Eigen::Map<const Eigen::RowVectorXf>(m.descriptor_.data(), d);
        }
    }

    // Adds a stage, quantised as the file stores it, and moves the training shapes with it.
    static Status addStage(LandmarkDetector& m, LandmarkDetector::Stage st, const RowMatrixXf& X,
                           Eigen::MatrixXf& current) {
        const int d = m.descriptorSize();
        m.stages_.push_back(std::move(st));
        auto reloaded = LandmarkDetector::fromBytes(m.toBytes(), "train-landmarks");
        if (!reloaded) return fail(reloaded.error());
        m.stages_.back() = reloaded->stages_.back();
        m.allocateScratch();
        std::vector<float> row(kCoords);
        for (int i = 0; i < static_cast<int>(X.rows()); ++i) {
            for (int k = 0; k < kCoords; ++k) row[k] = current(i, k);
            m.applyStage(m.stages_.back(),
                         std::span<const float>(X.data() + static_cast<size_t>(i) * d, d), row);
            for (int k = 0; k < kCoords; ++k) current(i, k) = row[k];
        }
        return {};
    }

    static Result<LandmarkDetector> train(const std::vector<LabelledImage>& images,
                                          const LandmarkTrainParams& p) {
        if (Status st = validate(p); !st) return fail(st.error());
        std::vector<GrayImage> greys;
        std::vector<TrainFace> faces;
        if (Status st = loadFaces(images, greys, faces); !st) return fail(st.error());
        if (faces.size() < 2)
            return fail("train-landmarks: need at least 2 faces with 68 points, got " +
                        std::to_string(faces.size()));

        LandmarkDetector m;
        m.canonical_ = p.canonical;
        m.margin_ = p.margin;
        m.cells_ = p.cells;
        m.bins_ = p.bins;
        m.weightBits_ = p.weightBits;
        m.passes_ = p.passes;
        const int copies = p.mirror ? 2 : 1;
        const int samples = static_cast<int>(faces.size()) * copies * p.perturbations;
        const int d = m.descriptorSize();
        const int c = m.cropSize();
        m.mean_ = meanShape(faces, copies);
        m.allocateScratch();

        std::vector<uint8_t> crops(static_cast<size_t>(samples) * c * c);
        Eigen::MatrixXf truth(samples, kCoords), current(samples, kCoords);
        if (Status st = makeSamples(m, p, greys, faces, crops, truth, current); !st)
            return fail(st.error());

        auto meanError = [&]() {  // mean point error in box units
            double e = 0;
            for (int i = 0; i < samples; ++i)
                for (int n = 0; n < kPoints; ++n)
                    e += std::hypot(truth(i, 2 * n) - current(i, 2 * n),
                                    truth(i, 2 * n + 1) - current(i, 2 * n + 1));
            return e / (static_cast<double>(samples) * kPoints);
        };
        if (p.verbose)
            std::printf(
                "train-landmarks: %zu faces, %d samples, descriptor %d; start error %.4f box\n",
                faces.size(), samples, d, meanError());

        RowMatrixXf X(samples, d);
        for (int s = 0; s < p.stages; ++s) {
            LandmarkDetector::Stage st;
            // The cells shrink linearly from cellFirst at the first stage to cellLast at the last.
            st.cell = p.stages == 1
                          ? p.cellFirst
                          : p.cellFirst + (p.cellLast - p.cellFirst) * static_cast<float>(s) /
                                              static_cast<float>(p.stages - 1);
            describeSamples(m, crops, current, st.cell, X);
            if (Status r = regressStage(X, (truth - current).cast<double>(), p, st); !r)
                return fail(r.error());
            if (Status r = addStage(m, std::move(st), X, current); !r) return fail(r.error());
            if (p.verbose)
                std::printf("train-landmarks: stage %d (cell %.1f px): error %.4f box\n", s,
                            m.stages_.back().cell, meanError());
        }
        return m;
    }

private:
    // A face box is at least this wide and high, as the detector's smallest.
    static constexpr float kMinBoxPx = 8.0f;
};

Result<LandmarkDetector> trainLandmarks(const std::vector<LabelledImage>& images,
                                        const LandmarkTrainParams& p) {
    return LandmarkTrainer::train(images, p);
}

}  // namespace am::vision
