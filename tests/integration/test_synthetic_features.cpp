// The feature-point tracker (vision/src/feature_tracker.h) on the synthetic camera's scenarios,
// against their exact truth: issue 6's expression figures. The head tracker and the feature
// points start on the first frame from the truth's points (what a perfect detector gives),
// so these figures are those of tracking and of the head-motion removal; detection is
// measured on real photos (tests/vision/test_landmarks.cpp).
//
// dv is compared in the head frame. The tracker's head frame has its own scale (its
// millimetres follow from the assumed head size), so both are taken in units of their own
// outer-eye distance and reported in the synthetic head's millimetres; only the x and y
// parts are compared (one camera gives no depth: the tracker's dv has none).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/image_io.h"
#include "feature_tracker.h"
#include "head_pose.h"
#include "pyramid.h"
#include "synthetic/scenario.h"
#include "synthetic/synthetic_head.h"
#include "synthetic_truth.h"
#include "test_data.h"

namespace am::test {
namespace {

constexpr size_t kF = static_cast<size_t>(kFeatureCount);
size_t idx(Feature f) {
    return static_cast<size_t>(f);
}

// The synthetic head's feature points (head frame, mm) for each frame of a scenario.
struct ExpressionTruth {
    std::vector<std::array<Vec3, kF>> dv;  // per frame, relative to the neutral face
    double eyeDistMm = 0;                  // outer eye corners, neutral face
    Vec3 mouthOpenDv = Vec3::Zero();       // lip_bottom at a full mouth opening
    std::string error;
};

ExpressionTruth expressionTruth(const std::string& name, size_t frames) {
    ExpressionTruth t;
    auto sc = hal::loadScenario(dataPath("synthetic/" + name + ".toml"));
    if (!sc) return t.error = sc.error(), t;
    auto photo = loadRgb(sc->texture);
    auto pts = hal::loadPts(sc->landmarks);
    if (!photo || !pts) return t.error = "photo or landmarks", t;
    auto head =
        hal::SyntheticHead::build(std::string(AM_SOURCE_DIR) + "/assets/avatar", *photo, *pts);
    if (!head) return t.error = head.error(), t;
    const auto neutral = head->featurePoints({});
    t.eyeDistMm =
        (neutral[idx(Feature::LEyeOuter)] - neutral[idx(Feature::REyeOuter)]).head<2>().norm();
    hal::HeadExpression open;
    open.mouthOpen = 1;
    t.mouthOpenDv =
        head->featurePoints(open)[idx(Feature::LipBottom)] - neutral[idx(Feature::LipBottom)];
    for (size_t n = 0; n < frames; ++n) {
        const hal::ScenarioState st = sc->at(static_cast<double>(n) / sc->fps);
        const hal::HeadExpression e{static_cast<float>(st.mouthOpen), static_cast<float>(st.smile),
                                    static_cast<float>(st.browsUp),
                                    static_cast<float>(st.eyesClosed)};
        const auto p = head->featurePoints(e);
        std::array<Vec3, kF> d;
        for (size_t k = 0; k < kF; ++k) d[k] = p[k] - neutral[k];
        t.dv.push_back(d);
    }
    return t;
}

// Exploration knobs (not used by CI; the figures in the comments are the defaults'):
// AM_FEATURE_ANCHOR, _SMOOTH, _WINDOW, _AFFINE, _MAXDV, _STAB, _GAIN, _AGREE, _BETA,
// _MINCUT override FeatureTrackerParams; AM_SCEN runs the leak tests on another scenario;
// AM_FEATURE_TRACE prints per frame.
vision::FeatureTrackerParams exploreParams() {
    vision::FeatureTrackerParams p;
    if (const char* a = std::getenv("AM_FEATURE_ANCHOR")) p.anchorNearDeg = std::atof(a);
    if (const char* s = std::getenv("AM_FEATURE_SMOOTH")) p.smooth = std::atoi(s) != 0;
    if (const char* w = std::getenv("AM_FEATURE_WINDOW")) p.windowShare = std::atof(w);
    if (const char* a = std::getenv("AM_FEATURE_AFFINE")) p.lk.affine = std::atoi(a) != 0;
    if (const char* a = std::getenv("AM_FEATURE_MAXDV")) p.maxDvScale = std::atof(a);
    if (const char* a = std::getenv("AM_FEATURE_STAB")) p.stabilise = std::atoi(a) != 0;
    if (const char* a = std::getenv("AM_FEATURE_GAIN")) p.matchBrightness = std::atoi(a) != 0;
    if (const char* a = std::getenv("AM_FEATURE_AGREE")) p.anchorAgreePx = std::atof(a);
    if (const char* a = std::getenv("AM_FEATURE_VIEW")) p.maxViewAngleDeg = std::atof(a);
    if (const char* a = std::getenv("AM_FEATURE_BETA")) p.smoothing.beta = std::atof(a);
    if (const char* a = std::getenv("AM_FEATURE_MINCUT")) p.smoothing.minCutoffHz = std::atof(a);
    return p;
}

struct FeatureRun {
    std::string error;
    std::vector<size_t> frame;                              // frame index of each tracked row
    std::vector<std::array<vision::FeaturePoint, kF>> out;  // the tracker's output per row
    std::vector<std::array<vision::FeatureStatus, kF>> status;
    double eyeDistMm = 0;  // the tracker's outer-eye distance, its own mm
    int lost = 0;
};

// Tracks a scenario's frames (with Gaussian noise of `noiseGrey` added to the luma).
FeatureRun trackScenario(const SyntheticRun& run, double noiseGrey = 0,
                         const vision::FeatureTrackerParams& fp = exploreParams()) {
    FeatureRun r;
    vision::HeadPoseParams hp;
    hp.focalPx = run.focalPx;
    vision::HeadPoseTracker head(hp);
    vision::FeatureTracker features(fp);
    vision::PyramidParams pp;
    pp.gradients = true;
    pp.maxLevel = hp.levels - 1;
    vision::Pyramid pyr[2];
    int cur = 0;
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0, noiseGrey);
    GrayImage noisy;
    for (size_t i = 0; i < run.frames.size(); ++i) {
        if (!run.truth[i].inView) return r.error = "face out of view", r;
        GrayView view = run.frames[i].view();
        if (noiseGrey > 0) {
            noisy = run.frames[i];
            for (int y = 0; y < noisy.height(); ++y)
                for (int x = 0; x < noisy.width(); ++x) {
                    uint8_t& px = noisy.row(y)[x];
                    px = static_cast<uint8_t>(std::clamp(std::lround(px + noise(rng)), 0L, 255L));
                }
            view = noisy.view();
        }
        if (!pyr[cur].build(view, pp)) return r.error = "pyramid", r;
        std::array<vision::FeaturePoint, kF> out{};
        if (!head.initialised()) {
            if (i > 0) return r.error = "lost at frame " + std::to_string(i), r;
            if (auto s = head.init(pyr[cur], faceBox(run.truth[i])); !s)
                return r.error = s.error(), r;
            std::array<Eigen::Vector2f, kF> pts;
            for (size_t k = 0; k < kF; ++k) pts[k] = run.truth[i].points[k].cast<float>();
            if (auto s = features.init(pyr[cur], head, pts); !s) return r.error = s.error(), r;
            r.eyeDistMm = features.eyeDistanceMm();
            features.initial(out);
        } else {
            if (!head.track(pyr[cur]).tracked) {
                ++r.lost;
                head.reset();
                continue;
            }
            features.track(pyr[1 - cur], pyr[cur], head, 1.0 / run.fps, out);
        }
        r.frame.push_back(i);
        r.out.push_back(out);
        r.status.push_back(features.status());
        cur = 1 - cur;
    }
    return r;
}

// dv of row `row` of the run, x and y in the truth's mm.
Eigen::Vector2d estimatedDv(const FeatureRun& r, const ExpressionTruth& t, size_t row, size_t k) {
    return r.out[row][k].dv.head<2>() * (t.eyeDistMm / vision::kOuterEyeMm);
}

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

bool trace() {
    return std::getenv("AM_FEATURE_TRACE") != nullptr;
}

// The leak of a scenario with a neutral face: every dv is head motion (or light) read as
// expression. Returns mean and 95th percentile of |dv| over all points and frames, as
// shares of a full mouth opening's dv (expressions.toml's lip_bottom).
struct Leak {
    double mean = 0, p95 = 0;
    std::string error;
};

Leak measureLeak(const std::string& name) {
    Leak result;
    const SyntheticRun run =
        runSyntheticCamera(std::getenv("AM_SCEN") ? std::getenv("AM_SCEN") : name);
    if (!run.error.empty()) return result.error = run.error, result;
    const ExpressionTruth truth = expressionTruth("expressions", 1);
    if (!truth.error.empty()) return result.error = truth.error, result;
    const FeatureRun r = trackScenario(run);
    if (!r.error.empty()) return result.error = r.error, result;
    if (r.lost != 0) return result.error = "head lost", result;
    const double mouth = truth.mouthOpenDv.head<2>().norm();
    std::vector<double> leak;      // every point of every frame, mm
    std::vector<double> frameMax;  // the largest of each frame
    std::array<double, kF> pointMax{};
    for (size_t row = 0; row < r.out.size(); ++row) {
        double m = 0;
        for (size_t k = 0; k < kF; ++k) {
            const double d = estimatedDv(r, truth, row, k).norm();
            leak.push_back(d);
            m = std::max(m, d);
            pointMax[k] = std::max(pointMax[k], d);
        }
        frameMax.push_back(m);
        if (trace()) {
            size_t worst = 0;
            for (size_t k = 0; k < kF; ++k)
                if (estimatedDv(r, truth, row, k).norm() > estimatedDv(r, truth, row, worst).norm())
                    worst = k;
            std::printf("%s frame %zu max leak %.2f mm (%s, status %d)\n", name.c_str(),
                        r.frame[row], m, std::string(kFeatureNames[worst]).c_str(),
                        static_cast<int>(r.status[row][worst]));
        }
        if (trace() && (r.frame[row] == 39 || r.frame[row] == 91))
            for (size_t k = 0; k < kF; ++k)
                std::printf("   %-13s dv %+.2f %+.2f  status %d\n",
                            std::string(kFeatureNames[k]).c_str(),
                            estimatedDv(r, truth, row, k).x(), estimatedDv(r, truth, row, k).y(),
                            static_cast<int>(r.status[row][k]));
    }
    double mean = 0;
    for (double d : leak) mean += d / static_cast<double>(leak.size());
    std::printf(
        "%s: full mouth opening %.1f mm; leaked dv mean %.2f mm (%.1f %%), 95th pct "
        "%.2f (%.1f %%), worst frame's worst point %.2f (%.1f %%)\n",
        name.c_str(), mouth, mean, 100 * mean / mouth, percentile(leak, 0.95),
        100 * percentile(leak, 0.95) / mouth, percentile(frameMax, 1.0),
        100 * percentile(frameMax, 1.0) / mouth);
    for (size_t k = 0; k < kF; ++k)
        std::printf("  %-13s worst %.2f mm\n", std::string(kFeatureNames[k]).c_str(), pointMax[k]);
    result.mean = mean / mouth;
    result.p95 = percentile(leak, 0.95) / mouth;
    return result;
}

// Issue 6's target: below 10 % of a full mouth opening. Met on the mean (measured 8.1 %);
// NOT met in the tail: the 95th percentile is 26 % (3.6 mm), mostly the brows (behind this
// face's glasses rims) and the outer brow facing the camera at 30 deg.
TEST(SyntheticFeatures, PureYawLeaksLittleExpression) {
    const Leak leak = measureLeak("yaw30");
    ASSERT_EQ(leak.error, "");
    EXPECT_LT(leak.mean, 0.10);
    EXPECT_LT(leak.p95, 0.33);
}

// The light falls to 0.45 and rises to 1.4 while the head turns +-30 deg (lighting.toml):
// measured 7.2 % mean, 26 % at the 95th percentile (before the brightness matching: 26 %
// mean, drifting lips and mouth corners).
TEST(SyntheticFeatures, LightChangeLeaksLittleExpression) {
    const Leak leak = measureLeak("lighting");
    ASSERT_EQ(leak.error, "");
    EXPECT_LT(leak.mean, 0.10);
    EXPECT_LT(leak.p95, 0.33);
}

TEST(SyntheticFeatures, ExpressionsComeThrough) {
    const SyntheticRun run = runSyntheticCamera("expressions");
    ASSERT_EQ(run.error, "");
    const ExpressionTruth truth = expressionTruth("expressions", run.frames.size());
    ASSERT_EQ(truth.error, "");
    const FeatureRun r = trackScenario(run);
    ASSERT_EQ(r.error, "");
    EXPECT_EQ(r.lost, 0);
    if (trace()) {
        const std::string dir = test::scratchDir("synthetic_features_trace");
        for (size_t f : {size_t(0), size_t(13)}) {
            GrayImage g = run.frames[f];
            for (size_t k = 0; k < kF; ++k) {
                const auto& t = run.truth[f].points[k];
                g.row(static_cast<int>(std::lround(t.y())))[std::lround(t.x())] = 255;
                const auto& o = r.out[f][k];
                g.row(static_cast<int>(std::lround(o.y)))[std::lround(o.x)] = 0;
            }
            (void)savePng(dir + "/expr_" + std::to_string(f) + ".png", g.view());
        }
    }
    std::array<double, kF> err{};
    size_t n = 0;
    for (size_t row = 0; row < r.out.size(); ++row, ++n) {
        const size_t f = r.frame[row];
        for (size_t k = 0; k < kF; ++k)
            err[k] += (estimatedDv(r, truth, row, k) - truth.dv[f][k].head<2>()).norm();
        if (trace())
            std::printf(
                "expr frame %zu lip_bottom y est %.2f truth %.2f | r_eye_top y %.2f %.2f | "
                "mouth_right x %.2f %.2f | r_brow_inner y %.2f %.2f\n",
                f, estimatedDv(r, truth, row, idx(Feature::LipBottom)).y(),
                truth.dv[f][idx(Feature::LipBottom)].y(),
                estimatedDv(r, truth, row, idx(Feature::REyeTop)).y(),
                truth.dv[f][idx(Feature::REyeTop)].y(),
                estimatedDv(r, truth, row, idx(Feature::MouthRight)).x(),
                truth.dv[f][idx(Feature::MouthRight)].x(),
                estimatedDv(r, truth, row, idx(Feature::RBrowInner)).y(),
                truth.dv[f][idx(Feature::RBrowInner)].y());
        if (trace()) {
            const auto& o = r.out[row][idx(Feature::LipBottom)];
            const auto& t = run.truth[f].points[idx(Feature::LipBottom)];
            std::printf("   lip_bottom px est %.2f %.2f truth %.2f %.2f status %d\n", o.x, o.y,
                        t.x(), t.y(), static_cast<int>(r.status[row][idx(Feature::LipBottom)]));
        }
    }
    double all = 0;
    std::printf("expressions: mean |dv error| per point (mm):\n");
    for (size_t k = 0; k < kF; ++k) {
        err[k] /= static_cast<double>(n);
        all += err[k] / kF;
        std::printf("  %-13s %.2f\n", std::string(kFeatureNames[k]).c_str(), err[k]);
    }
    std::printf("  all           %.2f (full mouth opening %.1f mm)\n", all,
                truth.mouthOpenDv.head<2>().norm());

    // The peaks, head still: each expression's main point at its full amount (the frame
    // where the truth is largest), recovered to a share of its size.
    struct Peak {
        const char* what;
        Feature f;
        int axis;
        size_t from, to;  // frames (15 fps) of its still phase
    };
    const Peak peaks[] = {
        {"mouth open: lip_bottom y", Feature::LipBottom, 1, 0, 23},
        {"smile: mouth_right x", Feature::MouthRight, 0, 23, 41},
        {"brows up: r_brow_inner y", Feature::RBrowInner, 1, 41, 59},
        {"eyes closed: r_eye_top y", Feature::REyeTop, 1, 59, 77},
        {"eyes closed: l_eye_top y", Feature::LEyeTop, 1, 59, 77},
    };
    double shareSum = 0;
    for (const Peak& p : peaks) {
        size_t best = 0;
        double truthPeak = 0;
        for (size_t row = 0; row < r.out.size(); ++row) {
            const size_t f = r.frame[row];
            if (f < p.from || f >= p.to) continue;
            const double v = truth.dv[f][idx(p.f)][p.axis];
            if (std::abs(v) > std::abs(truthPeak)) truthPeak = v, best = row;
        }
        const double est = estimatedDv(r, truth, best, idx(p.f))[p.axis];
        std::printf("  peak %-26s truth %+.2f mm, estimated %+.2f mm (frame %zu)\n", p.what,
                    truthPeak, est, r.frame[best]);
        EXPECT_GT(std::abs(truthPeak), 1.0) << p.what;
        // The right direction and most of the size (measured shares: mouth 0.74, smile 0.74,
        // brows 0.68, eyes 0.48 and 0.79): LK follows the texture around a point, which a
        // stretching face moves less than the point itself.
        const double share = est / truthPeak;
        std::printf("  %-26s recovered share %.2f\n", p.what, share);
        EXPECT_GT(share, 0.4) << p.what;
        EXPECT_LT(share, 1.25) << p.what;
        shareSum += share / static_cast<double>(std::size(peaks));
    }
    std::printf("  mean recovered share %.2f\n", shareSum);
    EXPECT_GT(shareSum, 0.6);
    EXPECT_LT(all, 1.1);  // measured 0.85 mm
}

TEST(SyntheticFeatures, StillNoisyFaceDoesNotJitter) {
    const SyntheticRun run = runSyntheticCamera("still");
    ASSERT_EQ(run.error, "");
    const FeatureRun r = trackScenario(run, /*noiseGrey=*/6.0);
    ASSERT_EQ(r.error, "");
    ASSERT_GT(r.out.size(), 30u);
    // Jitter: RMS distance of each point from its own mean position, after the filter's
    // first half second.
    const size_t skip = 8;
    double sum = 0, raw = 0;
    size_t n = 0;
    for (size_t k = 0; k < kF; ++k) {
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        for (size_t row = skip; row < r.out.size(); ++row)
            mean += Eigen::Vector2d(r.out[row][k].x, r.out[row][k].y) /
                    static_cast<double>(r.out.size() - skip);
        for (size_t row = skip; row < r.out.size(); ++row) {
            sum += (Eigen::Vector2d(r.out[row][k].x, r.out[row][k].y) - mean).squaredNorm();
            ++n;
        }
        (void)raw;
    }
    const double rms = std::sqrt(sum / static_cast<double>(n));
    // The truth is still: the mean error tells drift apart from jitter.
    double bias = 0;
    for (size_t k = 0; k < kF; ++k)
        bias += (Eigen::Vector2d(r.out.back()[k].x, r.out.back()[k].y) -
                 run.truth[r.frame.back()].points[k])
                    .norm() /
                kF;
    std::printf(
        "still + noise sigma 6: jitter %.3f px RMS over %zu point-frames; last frame %.2f px from "
        "the "
        "truth (mean over points)\n",
        rms, n, bias);
    EXPECT_LT(rms, 0.5);   // issue 6's target; measured 0.12 px
    EXPECT_LT(bias, 1.0);  // measured 0.22 px
}

}  // namespace
}  // namespace am::test
