// Sparse pyramidal LK: ours (vision/src/lk.h) against OpenCV's calcOpticalFlowPyrLK, single thread.
//
// Frames: the data has no 640x480 face clip, so the twelve BU ssm9 frames of
// tests/data/bu_ssm9_frames (320x240, real head motion) are upscaled 2x with bilinear
// interpolation (cv::resize INTER_LINEAR) to 640x480. The sequence is played forward and back
// (0..11..0), so every step is a real pair of consecutive frames.
// Points: cv::goodFeaturesToTrack on each frame (N strongest corners, quality 0.001, min
// distance 5), computed once outside the timed loop; both trackers get the same points.
//
// One benchmark iteration = one camera frame in a tracking loop: build the pyramid of the new
// frame (the previous frame's pyramid is kept from the last iteration, as the firmware does)
// and track N points from the previous frame into it, with residuals. That is OpenCV's most
// efficient use too: buildOpticalFlowPyramid once per frame (with derivatives, which its LK
// needs), then calcOpticalFlowPyrLK on the two pyramids. lk_opencv_images/... is the common
// call on two images (OpenCV then builds both pyramids on every call), for reference only.
// Names: lk_<who>/<points>/<window>/<levels>, levels = maxLevel (3 -> 4 pyramid levels).
// Our pyramid here has no gradient images (sparse LK does not use them); pyramid_ours/
// gradients/1 is the extra cost when the head tracker wants them. Both sides compute residuals.
// On a shared machine compare CPU time (and run with --benchmark_repetitions); wall time
// includes other processes' time slices.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "lk.h"
#include "pyramid.h"
#include "test_data.h"

namespace {

using namespace am;
using namespace am::vision;

struct Clip {
    std::vector<cv::Mat> frames;                    // 640x480 CV_8U
    std::vector<GrayImage> images;                  // the same pixels for us
    std::vector<std::vector<cv::Point2f>> corners;  // per frame, 400 strongest
    std::vector<int> order;                         // 0..11..1: forward and back
};

const Clip& clip() {
    static const Clip c = [] {
        Clip out;
        cv::setNumThreads(1);
        for (int n = 60; n <= 71; ++n) {
            char name[64];
            std::snprintf(name, sizeof name, "bu_ssm9_frames/frame_%03d.png", n);
            Result<GrayImage> img = loadGray(am::test::dataPath(name));
            if (!img.ok()) {
                std::fprintf(stderr, "bench_lk: %s\n", img.error().c_str());
                std::exit(1);
            }
            const GrayImage& g = img.value();
            cv::Mat small(g.height(), g.width(), CV_8U, const_cast<uint8_t*>(g.data()),
                          static_cast<size_t>(g.stride()));
            cv::Mat big;
            cv::resize(small, big, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
            GrayImage mine(640, 480);
            for (int y = 0; y < 480; ++y) std::copy_n(big.ptr<uint8_t>(y), 640, mine.row(y));
            std::vector<cv::Point2f> corners;
            cv::goodFeaturesToTrack(big, corners, 400, 0.001, 5);
            out.frames.push_back(big);
            out.images.push_back(std::move(mine));
            out.corners.push_back(std::move(corners));
        }
        const int n = static_cast<int>(out.frames.size());
        for (int i = 0; i < n; ++i) out.order.push_back(i);
        for (int i = n - 2; i >= 1; --i) out.order.push_back(i);
        return out;
    }();
    return c;
}

std::vector<Vec2f> toVec(const std::vector<cv::Point2f>& pts, size_t n) {
    std::vector<Vec2f> out;
    for (size_t i = 0; i < std::min(n, pts.size()); ++i) out.push_back(Vec2f(pts[i].x, pts[i].y));
    return out;
}

LkParams oursParams(int window, int levels, bool affine = false) {
    // minEigen 0.1024 is OpenCV's minEigThreshold 1e-4 in our units.
    return {.windowSize = window,
            .maxLevel = levels,
            .maxIterations = 30,
            .epsilon = 0.01f,
            .minEigen = 0.1024f,
            .affine = affine};
}

const cv::TermCriteria kCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);

// Accuracy on the benchmark's own frames and points: median end-point difference between
// the two trackers where both succeed, over all pairs of the sequence.
void accuracyCounters(benchmark::State& state, size_t n, int window, int levels) {
    const Clip& c = clip();
    LkTracker lk(oursParams(window, levels));
    Pyramid pa, pb;
    std::vector<double> epe;
    int both = 0, total = 0;
    for (size_t s = 0; s + 1 < c.order.size(); ++s) {
        const int a = c.order[s], b = c.order[s + 1];
        std::vector<cv::Point2f> in(
            c.corners[static_cast<size_t>(a)].begin(),
            c.corners[static_cast<size_t>(a)].begin() +
                static_cast<long>(std::min(n, c.corners[static_cast<size_t>(a)].size())));
        std::vector<cv::Point2f> cvOut;
        std::vector<uint8_t> cvSt;
        std::vector<float> cvErr;
        cv::calcOpticalFlowPyrLK(c.frames[static_cast<size_t>(a)], c.frames[static_cast<size_t>(b)],
                                 in, cvOut, cvSt, cvErr, cv::Size(window, window), levels,
                                 kCriteria);
        const std::vector<Vec2f> pts = toVec(in, n);
        std::vector<Vec2f> out(pts.size());
        std::vector<LkStatus> st(pts.size());
        (void)pa.build(c.images[static_cast<size_t>(a)].view(), {.maxLevel = levels});
        (void)pb.build(c.images[static_cast<size_t>(b)].view(), {.maxLevel = levels});
        (void)lk.track(pa, pb, pts, out, st);
        for (size_t i = 0; i < pts.size(); ++i) {
            ++total;
            if (st[i] == LkStatus::Ok && cvSt[i]) {
                ++both;
                epe.push_back((out[i] - Vec2f(cvOut[i].x, cvOut[i].y)).norm());
            }
        }
    }
    std::sort(epe.begin(), epe.end());
    state.counters["median_epe_vs_cv_px"] = epe.empty() ? -1 : epe[epe.size() / 2];
    state.counters["both_ok_share"] = total ? double(both) / total : 0;
}

void lkOursImpl(benchmark::State& state, bool affine) {
    const size_t n = static_cast<size_t>(state.range(0));
    const int window = static_cast<int>(state.range(1)), levels = static_cast<int>(state.range(2));
    const Clip& c = clip();
    LkTracker lk(oursParams(window, levels, affine));
    const PyramidParams pp{.maxLevel = levels};
    Pyramid pyr[2];
    std::vector<std::vector<Vec2f>> pts;
    for (const auto& corners : c.corners) pts.push_back(toVec(corners, n));
    std::vector<Vec2f> out(n);
    std::vector<LkStatus> st(n);
    std::vector<float> res(n);
    size_t step = 0;
    (void)pyr[0].build(c.images[static_cast<size_t>(c.order[0])].view(), pp);
    size_t tracked = 0;
    for (auto _ : state) {
        const size_t s = step % (c.order.size());
        const size_t a = static_cast<size_t>(c.order[s]);
        const size_t b = static_cast<size_t>(c.order[(s + 1) % c.order.size()]);
        Pyramid& prev = pyr[step & 1];
        Pyramid& next = pyr[(step + 1) & 1];
        (void)next.build(c.images[b].view(), pp);
        const size_t m = pts[a].size();
        (void)lk.track(prev, next, pts[a], std::span(out.data(), m), std::span(st.data(), m),
                       std::span(res.data(), m));
        benchmark::DoNotOptimize(out.data());
        tracked += m;
        ++step;
    }
    state.counters["points"] =
        static_cast<double>(tracked) / static_cast<double>(state.iterations());
    if (!affine) accuracyCounters(state, n, window, levels);
}

void lkOurs(benchmark::State& state) {
    lkOursImpl(state, false);
}
// For reference: with the affine window refinement (LkParams::affine), not an OpenCV pair.
void lkOursAffine(benchmark::State& state) {
    lkOursImpl(state, true);
}

void lkOpenCV(benchmark::State& state) {
    const size_t n = static_cast<size_t>(state.range(0));
    const int window = static_cast<int>(state.range(1)), levels = static_cast<int>(state.range(2));
    cv::setNumThreads(1);
    const Clip& c = clip();
    const cv::Size win(window, window);
    std::vector<cv::Mat> pyr[2];
    std::vector<std::vector<cv::Point2f>> pts;
    for (const auto& corners : c.corners)
        pts.emplace_back(corners.begin(),
                         corners.begin() + static_cast<long>(std::min(n, corners.size())));
    std::vector<cv::Point2f> out;
    std::vector<uint8_t> st;
    std::vector<float> err;
    size_t step = 0;
    cv::buildOpticalFlowPyramid(c.frames[static_cast<size_t>(c.order[0])], pyr[0], win, levels,
                                true);
    size_t tracked = 0;
    for (auto _ : state) {
        const size_t s = step % (c.order.size());
        const size_t a = static_cast<size_t>(c.order[s]);
        const size_t b = static_cast<size_t>(c.order[(s + 1) % c.order.size()]);
        std::vector<cv::Mat>& prev = pyr[step & 1];
        std::vector<cv::Mat>& next = pyr[(step + 1) & 1];
        cv::buildOpticalFlowPyramid(c.frames[b], next, win, levels, true);
        cv::calcOpticalFlowPyrLK(prev, next, pts[a], out, st, err, win, levels, kCriteria);
        benchmark::DoNotOptimize(out.data());
        tracked += pts[a].size();
        ++step;
    }
    state.counters["points"] =
        static_cast<double>(tracked) / static_cast<double>(state.iterations());
}

void lkOpenCVImages(benchmark::State& state) {
    const size_t n = static_cast<size_t>(state.range(0));
    const int window = static_cast<int>(state.range(1)), levels = static_cast<int>(state.range(2));
    cv::setNumThreads(1);
    const Clip& c = clip();
    std::vector<std::vector<cv::Point2f>> pts;
    for (const auto& corners : c.corners)
        pts.emplace_back(corners.begin(),
                         corners.begin() + static_cast<long>(std::min(n, corners.size())));
    std::vector<cv::Point2f> out;
    std::vector<uint8_t> st;
    std::vector<float> err;
    size_t step = 0;
    for (auto _ : state) {
        const size_t s = step % (c.order.size());
        const size_t a = static_cast<size_t>(c.order[s]);
        const size_t b = static_cast<size_t>(c.order[(s + 1) % c.order.size()]);
        cv::calcOpticalFlowPyrLK(c.frames[a], c.frames[b], pts[a], out, st, err,
                                 cv::Size(window, window), levels, kCriteria);
        benchmark::DoNotOptimize(out.data());
        ++step;
    }
}

// Pyramid alone, 640x480, maxLevel 3: ours without and with gradients, OpenCV with derivatives.
void pyramidOurs(benchmark::State& state) {
    const Clip& c = clip();
    Pyramid pyr;
    const PyramidParams pp{.maxLevel = 3, .gradients = state.range(0) != 0};
    size_t i = 0;
    for (auto _ : state) {
        (void)pyr.build(c.images[i++ % c.images.size()].view(), pp);
        benchmark::DoNotOptimize(pyr.level(3).data());
    }
}

void pyramidOpenCV(benchmark::State& state) {
    cv::setNumThreads(1);
    const Clip& c = clip();
    std::vector<cv::Mat> pyr;
    size_t i = 0;
    for (auto _ : state) {
        cv::buildOpticalFlowPyramid(c.frames[i++ % c.frames.size()], pyr, cv::Size(21, 21), 3,
                                    state.range(0) != 0);
        benchmark::DoNotOptimize(pyr.back().data);
    }
}

// The head tracker's path: intensity + gradients bilinearly at N scattered sub-pixel positions
// of a 640x480 level (gradients precomputed by the pyramid), and intensity alone.
void sampleGradOurs(benchmark::State& state) {
    const Clip& c = clip();
    Pyramid pyr;
    (void)pyr.build(c.images[0].view(), {.maxLevel = 0, .gradients = true});
    const size_t n = static_cast<size_t>(state.range(0));
    std::vector<Vec2f> pts(n);
    uint32_t seed = 12345;
    auto rnd = [&seed] {
        seed = seed * 1664525u + 1013904223u;
        return static_cast<float>(seed >> 8) / static_cast<float>(1 << 24);
    };
    for (Vec2f& p : pts) p = Vec2f(160 + 320 * rnd(), 120 + 240 * rnd());
    std::vector<int16_t> I(n), gx(n), gy(n);
    std::vector<uint8_t> valid(n);
    const bool withGradients = state.range(1) != 0;
    for (auto _ : state) {
        const int k = withGradients ? sampleIntensityGradients(pyr.level(0), pyr.gradX(0),
                                                               pyr.gradY(0), pts, I, gx, gy, valid)
                                    : sampleIntensity(pyr.level(0), pts, I, valid);
        benchmark::DoNotOptimize(k);
        benchmark::DoNotOptimize(I.data());
    }
    state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n));
}

void lkArgs(benchmark::internal::Benchmark* b) {
    for (const int points : {100, 400})
        for (const int window : {15, 21}) b->Args({points, window, 3});
    b->Unit(benchmark::kMicrosecond);
}

BENCHMARK(lkOurs)->Name("lk_ours")->Apply(lkArgs);
BENCHMARK(lkOursAffine)->Name("lk_ours_affine")->Apply(lkArgs);
BENCHMARK(lkOpenCV)->Name("lk_opencv")->Apply(lkArgs);
BENCHMARK(lkOpenCVImages)->Name("lk_opencv_images")->Apply(lkArgs);
BENCHMARK(sampleGradOurs)
    ->Name("sample_ours/points/gradients")
    ->Args({4096, 0})
    ->Args({4096, 1})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(pyramidOurs)
    ->Name("pyramid_ours/gradients")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(pyramidOpenCV)
    ->Name("pyramid_opencv/derivatives")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
