// Sparse pyramidal LK (vision/src/lk.h) on analytic images with exact known motion, on failure
// cases, and against OpenCV's calcOpticalFlowPyrLK on a real face clip.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "core/image_io.h"
#include "lk.h"
#include "pyramid.h"
#include "test_data.h"

#ifdef AM_HAVE_OPENCV
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#endif

namespace am::vision {
namespace {

// A smooth aperiodic texture: 24 plane waves with random directions, wavelengths log-uniform
// from 9 to 314 pixels, so that every level of a 4-level pyramid is textured and no shift is
// ambiguous; it can be sampled exactly at any real position.
struct Wave {
    double kx, ky, phase;
};

const std::vector<Wave>& waves() {
    static const std::vector<Wave> w = [] {
        std::vector<Wave> out;
        std::mt19937 rng(1234);
        std::uniform_real_distribution<double> u(0, 1);
        for (int i = 0; i < 24; ++i) {
            const double k = 0.02 * std::pow(0.7 / 0.02, u(rng));  // rad / pixel
            const double dir = 2 * M_PI * u(rng);
            out.push_back({k * std::cos(dir), k * std::sin(dir), 2 * M_PI * u(rng)});
        }
        return out;
    }();
    return w;
}

double texture(double x, double y) {
    double v = 128;
    for (const Wave& w : waves()) v += 11.0 * std::sin(w.kx * x + w.ky * y + w.phase);
    return v;
}

// Image of the texture moved by the map p -> A p + t (about the image centre c):
// out(x) = texture(A^-1 (x - c - t) + c).
GrayImage warpedTexture(int w, int h, const Eigen::Matrix2d& A, const Eigen::Vector2d& t) {
    GrayImage img(w, h);
    const Eigen::Vector2d c(w / 2.0, h / 2.0);
    const Eigen::Matrix2d Ai = A.inverse();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Eigen::Vector2d s = Ai * (Eigen::Vector2d(x, y) - c - t) + c;
            img(x, y) =
                static_cast<uint8_t>(std::clamp(std::lround(texture(s.x(), s.y())), 0L, 255L));
        }
    return img;
}

Vec2f moved(const Vec2f& p, const Eigen::Matrix2d& A, const Eigen::Vector2d& t, int w, int h) {
    const Eigen::Vector2d c(w / 2.0, h / 2.0);
    const Eigen::Vector2d q = A * (p.cast<double>() - c) + c + t;
    return q.cast<float>();
}

std::vector<Vec2f> grid(int w, int h, int margin, int step) {
    std::vector<Vec2f> pts;
    for (int y = margin; y <= h - margin; y += step)
        for (int x = margin; x <= w - margin; x += step) pts.push_back(Vec2f(x + 0.37f, y + 0.61f));
    return pts;
}

struct Outcome {
    double maxError = 0;
    double meanError = 0;
    int ok = 0;
    int total = 0;
};

Outcome trackAndMeasure(const LkParams& params, const Eigen::Matrix2d& A, const Eigen::Vector2d& t,
                        int margin = 40, int w = 320, int h = 240) {
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    const GrayImage b = warpedTexture(w, h, A, t);
    Pyramid pa, pb;
    EXPECT_TRUE(pa.build(a.view(), {.maxLevel = params.maxLevel}).ok());
    EXPECT_TRUE(pb.build(b.view(), {.maxLevel = params.maxLevel}).ok());
    const std::vector<Vec2f> pts = grid(w, h, margin, 20);
    std::vector<Vec2f> out(pts.size());
    std::vector<LkStatus> st(pts.size());
    LkTracker lk(params);
    EXPECT_TRUE(lk.track(pa, pb, pts, out, st).ok());
    Outcome o;
    o.total = static_cast<int>(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
        if (st[i] != LkStatus::Ok) continue;
        const double e = (out[i] - moved(pts[i], A, t, w, h)).norm();
        o.maxError = std::max(o.maxError, e);
        o.meanError += e;
        ++o.ok;
    }
    if (o.ok) o.meanError /= o.ok;
    return o;
}

Eigen::Matrix2d rotation(double deg) {
    const double r = deg * M_PI / 180;
    Eigen::Matrix2d R;
    R << std::cos(r), -std::sin(r), std::sin(r), std::cos(r);
    return R;
}

TEST(LkTest, RecoversSubPixelTranslation) {
    for (const Eigen::Vector2d& t :
         {Eigen::Vector2d(0.3, -0.7), Eigen::Vector2d(1.45, 0.55), Eigen::Vector2d(-2.2, 3.3)}) {
        const Outcome o = trackAndMeasure({}, Eigen::Matrix2d::Identity(), t);
        EXPECT_EQ(o.ok, o.total) << t.transpose();
        EXPECT_LT(o.maxError, 0.05) << t.transpose();
        std::printf("translation %5.2f %5.2f: %d/%d ok, mean %.4f max %.4f px\n", t.x(), t.y(),
                    o.ok, o.total, o.meanError, o.maxError);
    }
}

#ifdef AM_HAVE_OPENCV
// OpenCV's calcOpticalFlowPyrLK on the same images and points (its defaults: 3 levels, 30
// iterations, 0.01 px).
Outcome opencvMeasure(const Eigen::Matrix2d& A, const Eigen::Vector2d& t, int margin = 40,
                      int w = 320, int h = 240, int window = 21) {
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    const GrayImage b = warpedTexture(w, h, A, t);
    cv::Mat ma(h, w, CV_8U, const_cast<uint8_t*>(a.data()), static_cast<size_t>(a.stride()));
    cv::Mat mb(h, w, CV_8U, const_cast<uint8_t*>(b.data()), static_cast<size_t>(b.stride()));
    const std::vector<Vec2f> pts = grid(w, h, margin, 20);
    std::vector<cv::Point2f> in, out;
    for (const Vec2f& p : pts) in.emplace_back(p.x(), p.y());
    std::vector<uint8_t> st;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(ma, mb, in, out, st, err, cv::Size(window, window));
    Outcome o;
    o.total = static_cast<int>(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
        if (!st[i]) continue;
        const double e = (Vec2f(out[i].x, out[i].y) - moved(pts[i], A, t, w, h)).norm();
        o.maxError = std::max(o.maxError, e);
        o.meanError += e;
        ++o.ok;
    }
    if (o.ok) o.meanError /= o.ok;
    return o;
}
#endif

// The window model is a translation, so a rotation biases it in proportion to the angle
// (about 0.05 px mean per degree with 21x21 windows on this texture, for OpenCV as for us).
// Every window width runs its own compiled kernels (padded widths 8 .. 64): all must work.
// Small windows are noisier (uint8 rounding of the images over fewer pixels), for OpenCV too.
TEST(LkTest, EveryWindowSizeRecoversTranslation) {
    const Eigen::Vector2d t(1.7, -0.6);
    for (const int window : {5, 7, 9, 13, 15, 17, 21, 23, 31, 33, 41, 47, 55, 63}) {
        const Outcome o =
            trackAndMeasure({.windowSize = window}, Eigen::Matrix2d::Identity(), t, 40);
        EXPECT_GE(o.ok, o.total * 95 / 100) << window;
        if (window >= 15) {
            EXPECT_LT(o.meanError, 0.02) << window;
            EXPECT_LT(o.maxError, 0.05) << window;
        } else {
            EXPECT_LT(o.meanError, 0.1) << window;
        }
#ifdef AM_HAVE_OPENCV
        const Outcome cv = opencvMeasure(Eigen::Matrix2d::Identity(), t, 40, 320, 240, window);
        EXPECT_LE(o.meanError, cv.meanError * 1.1 + 0.002) << window;
        std::printf(
            "window %2d: ours %d/%d ok mean %.4f max %.4f px; OpenCV %d/%d mean %.4f max %.4f px\n",
            window, o.ok, o.total, o.meanError, o.maxError, cv.ok, cv.total, cv.meanError,
            cv.maxError);
#endif
    }
}

TEST(LkTest, RecoversSmallRotation) {
    const Outcome o = trackAndMeasure({}, rotation(0.5), Eigen::Vector2d(0.8, -0.4));
    EXPECT_EQ(o.ok, o.total);
    EXPECT_LT(o.meanError, 0.05);
    EXPECT_LT(o.maxError, 0.1);
    std::printf("rotation 0.5 deg: %d/%d ok, mean %.4f max %.4f px\n", o.ok, o.total, o.meanError,
                o.maxError);
#ifdef AM_HAVE_OPENCV
    for (const double deg : {1.0, 3.0}) {
        const Outcome ours = trackAndMeasure({}, rotation(deg), Eigen::Vector2d(0.8, -0.4));
        const Outcome cv = opencvMeasure(rotation(deg), Eigen::Vector2d(0.8, -0.4));
        EXPECT_LE(ours.meanError, cv.meanError * 1.05 + 0.001) << deg;
        std::printf("rotation %.0f deg: ours mean %.4f max %.4f, OpenCV mean %.4f max %.4f px\n",
                    deg, ours.meanError, ours.maxError, cv.meanError, cv.maxError);
    }
#endif
}

TEST(LkTest, RecoversAffineMotion) {
    Eigen::Matrix2d A;
    A << 1.01, 0.006, -0.004, 0.99;
    const Outcome o = trackAndMeasure({}, A, Eigen::Vector2d(-1.3, 2.1));
    EXPECT_EQ(o.ok, o.total);
    EXPECT_LT(o.meanError, 0.05);
    EXPECT_LT(o.maxError, 0.1);
    std::printf("affine (1%% scale, 0.5%% shear): %d/%d ok, mean %.4f max %.4f px\n", o.ok, o.total,
                o.meanError, o.maxError);
#ifdef AM_HAVE_OPENCV
    const Outcome cv = opencvMeasure(A, Eigen::Vector2d(-1.3, 2.1));
    EXPECT_LE(o.meanError, cv.meanError * 1.05 + 0.001);
    std::printf("affine: OpenCV mean %.4f max %.4f px\n", cv.meanError, cv.maxError);
#endif
}

// The affine window option removes that bias: 3 degrees and 3 % scale with shear.
TEST(LkTest, AffineWindowRecoversRotationAndAffineMotion) {
    Eigen::Matrix2d A;
    A << 1.03, 0.02, -0.015, 0.97;
    for (const auto& [name, M] :
         {std::pair{"rotation 3 deg", rotation(3.0)}, std::pair{"affine 3 %", A},
          std::pair{"rotation 8 deg", rotation(8.0)}}) {
        const Outcome plain = trackAndMeasure({}, M, Eigen::Vector2d(0.8, -0.4));
        const Outcome affine = trackAndMeasure({.affine = true}, M, Eigen::Vector2d(0.8, -0.4));
        EXPECT_EQ(affine.ok, affine.total) << name;
        EXPECT_LT(affine.maxError, 0.05) << name;
        EXPECT_GT(plain.meanError, 3 * affine.meanError) << name;
        std::printf(
            "%s: translation model mean %.4f max %.4f px; affine window mean %.4f max %.4f px\n",
            name, plain.meanError, plain.maxError, affine.meanError, affine.maxError);
    }
    // Pure translation: the extra parameters change nothing measurable.
    const Outcome t =
        trackAndMeasure({.affine = true}, Eigen::Matrix2d::Identity(), Eigen::Vector2d(1.45, 0.55));
    EXPECT_EQ(t.ok, t.total);
    EXPECT_LT(t.maxError, 0.05);
}

TEST(LkTest, LargeMotionNeedsThePyramid) {
    const Eigen::Vector2d t(14.3, -9.6);
    const Outcome withPyramid =
        trackAndMeasure({.maxLevel = 3}, Eigen::Matrix2d::Identity(), t, 50);
    EXPECT_EQ(withPyramid.ok, withPyramid.total);
    EXPECT_LT(withPyramid.maxError, 0.05);
    const Outcome flat = trackAndMeasure({.maxLevel = 0}, Eigen::Matrix2d::Identity(), t, 50);
    // Without levels the same motion is beyond the window's reach: most points are wrong.
    EXPECT_GT(flat.meanError, 1.0);
    std::printf("motion (14.3, -9.6): pyramid mean %.4f max %.4f px; level 0 only mean %.2f px\n",
                withPyramid.meanError, withPyramid.maxError, flat.meanError);
}

TEST(LkTest, InitialGuessReachesMotionBeyondThePyramid) {
    const int w = 320, h = 240;
    const Eigen::Vector2d t(37.6, 21.2);
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    const GrayImage b = warpedTexture(w, h, Eigen::Matrix2d::Identity(), t);
    Pyramid pa, pb;
    ASSERT_TRUE(pa.build(a.view(), {.maxLevel = 1}).ok());
    ASSERT_TRUE(pb.build(b.view(), {.maxLevel = 1}).ok());
    std::vector<Vec2f> pts;
    for (const Vec2f& p : grid(w, h, 40, 20))
        if (p.x() < w - 80 && p.y() < h - 60) pts.push_back(p);
    std::vector<Vec2f> out(pts.size()), guessed(pts.size());
    std::vector<LkStatus> st(pts.size());
    LkTracker lk({.maxLevel = 1});
    // No guess: 2 levels cannot reach 43 px.
    ASSERT_TRUE(lk.track(pa, pb, pts, out, st).ok());
    int wrongWithout = 0;
    for (size_t i = 0; i < pts.size(); ++i)
        wrongWithout += st[i] != LkStatus::Ok ||
                        (out[i] - moved(pts[i], Eigen::Matrix2d::Identity(), t, w, h)).norm() > 1;
    EXPECT_GT(wrongWithout, static_cast<int>(pts.size()) * 8 / 10);
    // A prediction 2.5 px off (as head motion would give): all recovered.
    for (size_t i = 0; i < pts.size(); ++i) guessed[i] = pts[i] + Vec2f(35.f, 23.f);
    ASSERT_TRUE(lk.track(pa, pb, pts, guessed, st, {}, true).ok());
    double worst = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        ASSERT_EQ(st[i], LkStatus::Ok);
        worst = std::max(
            worst,
            double((guessed[i] - moved(pts[i], Eigen::Matrix2d::Identity(), t, w, h)).norm()));
    }
    EXPECT_LT(worst, 0.05);
    std::printf("initial guess: %d/%zu wrong without, max error %.4f px with\n", wrongWithout,
                pts.size(), worst);
}

TEST(LkTest, PointsLeavingTheImageAreFlagged) {
    const int w = 320, h = 240;
    const Eigen::Vector2d t(24, 0);
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    const GrayImage b = warpedTexture(w, h, Eigen::Matrix2d::Identity(), t);
    Pyramid pa, pb;
    ASSERT_TRUE(pa.build(a.view()).ok());
    ASSERT_TRUE(pb.build(b.view()).ok());
    // Column 300 moves to 324 (outside); column 150 stays inside; (-5, y) starts outside.
    std::vector<Vec2f> pts;
    for (int y = 40; y <= 200; y += 40) {
        pts.push_back(Vec2f(300.5f, float(y)));
        pts.push_back(Vec2f(150.5f, float(y)));
        pts.push_back(Vec2f(-40.f, float(y)));
    }
    std::vector<Vec2f> out(pts.size());
    std::vector<LkStatus> st(pts.size());
    LkTracker lk;
    ASSERT_TRUE(lk.track(pa, pb, pts, out, st).ok());
    for (size_t i = 0; i < pts.size(); i += 3) {
        EXPECT_EQ(st[i], LkStatus::OutOfImage) << i << " " << out[i].transpose();
        EXPECT_EQ(st[i + 1], LkStatus::Ok);
        EXPECT_LT((out[i + 1] - pts[i + 1] - Vec2f(24, 0)).norm(), 0.05);
        EXPECT_EQ(st[i + 2], LkStatus::OutOfImage);
    }
}

TEST(LkTest, UntexturedAndEdgeOnlyPatchesAreFlagged) {
    const int w = 320, h = 240;
    GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    GrayImage b = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d(1.2, 0.4));
    // Left third flat grey, a band with a single vertical edge (aperture problem).
    for (GrayImage* img : {&a, &b})
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < 100; ++x) (*img)(x, y) = 90;
            for (int x = 100; x < 200 && y < 120; ++x) (*img)(x, y) = x < 150 ? 60 : 190;
        }
    Pyramid pa, pb;
    ASSERT_TRUE(pa.build(a.view()).ok());
    ASSERT_TRUE(pb.build(b.view()).ok());
    const std::vector<Vec2f> pts = {Vec2f(50, 120), Vec2f(40, 60), Vec2f(150, 50), Vec2f(260, 180)};
    std::vector<Vec2f> out(pts.size());
    std::vector<LkStatus> st(pts.size());
    LkTracker lk;
    ASSERT_TRUE(lk.track(pa, pb, pts, out, st).ok());
    EXPECT_EQ(st[0], LkStatus::Untextured);
    EXPECT_EQ(st[1], LkStatus::Untextured);
    EXPECT_EQ(st[2], LkStatus::Untextured);  // straight edge: G has rank 1
    EXPECT_EQ(st[3], LkStatus::Ok);          // textured control point
}

TEST(LkTest, ForwardBackwardRejectsOccludedPoints) {
    const int w = 320, h = 240;
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    GrayImage b = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d(1.5, -0.8));
    // An occluder with its own texture covers [180, 300) x [60, 200) in the next frame.
    std::mt19937 rng(21);
    std::uniform_int_distribution<int> noise(0, 255);
    GrayImage blob(120 / 4, 140 / 4);
    for (int y = 0; y < blob.height(); ++y)
        for (int x = 0; x < blob.width(); ++x) blob(x, y) = static_cast<uint8_t>(noise(rng));
    for (int y = 60; y < 200; ++y)
        for (int x = 180; x < 300; ++x) b(x, y) = blob((x - 180) / 4, (y - 60) / 4);
    Pyramid pa, pb;
    ASSERT_TRUE(pa.build(a.view()).ok());
    ASSERT_TRUE(pb.build(b.view()).ok());
    std::vector<Vec2f> occluded, clean;
    for (const Vec2f& p : grid(w, h, 30, 10)) {
        if (p.x() > 200 && p.x() < 280 && p.y() > 80 && p.y() < 180) occluded.push_back(p);
        if (p.x() < 140) clean.push_back(p);
    }
    LkTracker lk({.forwardBackward = true, .fbThreshold = 0.5f});
    auto countOk = [&](const std::vector<Vec2f>& pts, LkTracker& tracker) {
        std::vector<Vec2f> out(pts.size());
        std::vector<LkStatus> st(pts.size());
        EXPECT_TRUE(tracker.track(pa, pb, pts, out, st).ok());
        return static_cast<int>(std::count(st.begin(), st.end(), LkStatus::Ok));
    };
    LkTracker plain;
    const int occludedOkPlain = countOk(occluded, plain);
    const int occludedOk = countOk(occluded, lk);
    const int cleanOk = countOk(clean, lk);
    EXPECT_LE(occludedOk, static_cast<int>(occluded.size()) / 10);
    EXPECT_GE(cleanOk, static_cast<int>(clean.size()) * 98 / 100);
    EXPECT_GT(occludedOkPlain, occludedOk);  // the check is what rejects them
    std::printf("forward-backward: occluded %d/%zu kept (without check %d), clean %d/%zu kept\n",
                occludedOk, occluded.size(), occludedOkPlain, cleanOk, clean.size());
}

TEST(LkTest, ResidualIsTheMeanAbsoluteDifference) {
    const int w = 160, h = 120;
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    GrayImage b = a;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) b(x, y) = static_cast<uint8_t>(std::min(255, a(x, y) + 12));
    Pyramid pa, pb;
    ASSERT_TRUE(pa.build(a.view()).ok());
    ASSERT_TRUE(pb.build(b.view()).ok());
    const std::vector<Vec2f> pts = {Vec2f(80.3f, 60.2f), Vec2f(40.7f, 50.1f)};
    std::vector<Vec2f> out(2);
    std::vector<LkStatus> st(2);
    std::vector<float> res(2);
    LkTracker lk;
    ASSERT_TRUE(lk.track(pa, pa, pts, out, st, res).ok());
    EXPECT_LT(res[0], 0.1f);
    EXPECT_LT((out[0] - pts[0]).norm(), 0.01f);
    ASSERT_TRUE(lk.track(pa, pb, pts, out, st, res).ok());
    EXPECT_NEAR(res[0], 12.f, 1.5f);  // a brightness offset the LK model does not absorb
    LkTracker strict({.maxResidual = 5.f});
    ASSERT_TRUE(strict.track(pa, pb, pts, out, st).ok());
    EXPECT_EQ(st[0], LkStatus::LargeResidual);
}

TEST(LkTest, DoesNotAllocateAfterWarmUp) {
    const int w = 320, h = 240;
    const GrayImage a = warpedTexture(w, h, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    const GrayImage b = warpedTexture(w, h, rotation(0.5), Eigen::Vector2d(2.5, -1.5));
    Pyramid pa, pb;
    const std::vector<Vec2f> pts = grid(w, h, 5, 10);  // includes border windows
    std::vector<Vec2f> out(pts.size());
    std::vector<LkStatus> st(pts.size());
    std::vector<float> res(pts.size());
    LkTracker lk({.forwardBackward = true, .maxResidual = 50.f});
    ASSERT_TRUE(pa.build(a.view()).ok());  // warm-up: first frame, first call
    ASSERT_TRUE(pb.build(b.view()).ok());
    ASSERT_TRUE(lk.track(pa, pb, pts, out, st, res).ok());
    const long before = test::allocations();
    EXPECT_GT(before, 0);  // the counter sees this program's allocations
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(pa.build(i % 2 ? a.view() : b.view()).ok());
        ASSERT_TRUE(lk.track(pb, pa, pts, out, st, res).ok());
        ASSERT_TRUE(lk.track(pb, pa, std::span(pts).first(10), std::span(out).first(10),
                             std::span(st).first(10))
                        .ok());
    }
    EXPECT_EQ(test::allocations() - before, 0);
    EXPECT_GT(std::count(st.begin(), st.end(), LkStatus::Ok), 5);
}

TEST(LkTest, NonFiniteOrHugeInputIsOutOfImage) {
    const GrayImage a = warpedTexture(64, 48, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    Pyramid pa;
    ASSERT_TRUE(pa.build(a.view()).ok());
    const float inf = std::numeric_limits<float>::infinity(),
                nan = std::numeric_limits<float>::quiet_NaN();
    const std::vector<Vec2f> pts = {Vec2f(nan, 3), Vec2f(inf, 3), Vec2f(1e30f, -1e30f),
                                    Vec2f(30, 20)};
    std::vector<Vec2f> out = {Vec2f(0, 0), Vec2f(0, 0), Vec2f(0, 0), Vec2f(nan, 0)};
    std::vector<LkStatus> st(pts.size());
    LkTracker lk;
    ASSERT_TRUE(lk.track(pa, pa, pts, out, st, {}, true).ok());
    EXPECT_EQ(st[0], LkStatus::OutOfImage);
    EXPECT_EQ(st[1], LkStatus::OutOfImage);
    EXPECT_EQ(st[2], LkStatus::OutOfImage);
    EXPECT_EQ(st[3], LkStatus::OutOfImage);  // a NaN guess
}

TEST(LkTest, RejectsBadArguments) {
    LkTracker lk;
    EXPECT_FALSE(lk.setParams({.windowSize = 3}).ok());
    EXPECT_FALSE(lk.setParams({.windowSize = 65}).ok());
    EXPECT_FALSE(lk.setParams({.maxIterations = 0}).ok());
    EXPECT_EQ(lk.params().windowSize, 21);
    const GrayImage a = warpedTexture(64, 48, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    const GrayImage b = warpedTexture(80, 48, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero());
    Pyramid pa, pb;
    ASSERT_TRUE(pa.build(a.view()).ok());
    ASSERT_TRUE(pb.build(b.view()).ok());
    std::vector<Vec2f> pts(3), out(3);
    std::vector<LkStatus> st(3);
    EXPECT_FALSE(lk.track(pa, pb, pts, out, st).ok());
    std::vector<LkStatus> st2(2);
    EXPECT_FALSE(lk.track(pa, pa, pts, out, st2).ok());
    Pyramid empty;
    EXPECT_FALSE(lk.track(empty, pa, pts, out, st).ok());
}

#ifdef AM_HAVE_OPENCV
// Real face clip (tests/data/bu_ssm9_frames, 320x240): the same corners tracked by both over
// 11 consecutive frame pairs, same window, levels and termination criteria.
TEST(LkTest, AgreesWithOpenCVOnARealFaceClip) {
    std::vector<GrayImage> frames;
    for (int n = 60; n <= 71; ++n) {
        char name[64];
        std::snprintf(name, sizeof name, "bu_ssm9_frames/frame_%03d.png", n);
        Result<GrayImage> img = loadGray(test::dataPath(name));
        ASSERT_TRUE(img.ok()) << img.error();
        frames.push_back(std::move(img.value()));
    }
    for (const int window : {15, 21}) {
        LkTracker lk({.windowSize = window,
                      .maxLevel = 3,
                      .maxIterations = 30,
                      .epsilon = 0.01f,
                      .minEigen = 0.1024f});
        std::vector<double> epe;
        int both = 0, oursOnly = 0, theirsOnly = 0, total = 0;
        Pyramid pa, pb;
        for (size_t f = 0; f + 1 < frames.size(); ++f) {
            const GrayImage& a = frames[f];
            const GrayImage& b = frames[f + 1];
            cv::Mat ma(a.height(), a.width(), CV_8U, const_cast<uint8_t*>(a.data()),
                       static_cast<size_t>(a.stride()));
            cv::Mat mb(b.height(), b.width(), CV_8U, const_cast<uint8_t*>(b.data()),
                       static_cast<size_t>(b.stride()));
            std::vector<cv::Point2f> corners;
            cv::goodFeaturesToTrack(ma, corners, 300, 0.01, 5);
            std::vector<cv::Point2f> cvNext;
            std::vector<uint8_t> cvStatus;
            std::vector<float> cvErr;
            cv::calcOpticalFlowPyrLK(
                ma, mb, corners, cvNext, cvStatus, cvErr, cv::Size(window, window), 3,
                cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
            std::vector<Vec2f> pts(corners.size()), out(corners.size());
            for (size_t i = 0; i < corners.size(); ++i) pts[i] = Vec2f(corners[i].x, corners[i].y);
            std::vector<LkStatus> st(pts.size());
            ASSERT_TRUE(pa.build(a.view()).ok());
            ASSERT_TRUE(pb.build(b.view()).ok());
            ASSERT_TRUE(lk.track(pa, pb, pts, out, st).ok());
            for (size_t i = 0; i < pts.size(); ++i) {
                ++total;
                const bool ours = st[i] == LkStatus::Ok, theirs = cvStatus[i] != 0;
                if (ours && theirs) {
                    ++both;
                    epe.push_back((out[i] - Vec2f(cvNext[i].x, cvNext[i].y)).norm());
                } else if (ours) {
                    ++oursOnly;
                } else if (theirs) {
                    ++theirsOnly;
                }
            }
        }
        ASSERT_GT(both, 1000);
        std::sort(epe.begin(), epe.end());
        const double median = epe[epe.size() / 2];
        const double p90 = epe[epe.size() * 9 / 10];
        const double within01 =
            double(std::lower_bound(epe.begin(), epe.end(), 0.1) - epe.begin()) /
            double(epe.size());
        EXPECT_LT(median, 0.1);
        EXPECT_GE(both, total * 95 / 100);
        EXPECT_LE(theirsOnly, total / 100);
        std::printf(
            "window %d: %d points, both ok %d, ours only %d, OpenCV only %d; end-point difference "
            "median "
            "%.4f px, 90%% %.4f px, %.1f%% below 0.1 px\n",
            window, total, both, oursOnly, theirsOnly, median, p90, 100 * within01);
    }
}
#endif

}  // namespace
}  // namespace am::vision
