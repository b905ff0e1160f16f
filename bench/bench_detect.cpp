// Face detection time per 640x480 frame: our HT-skin + eigenface detector and OpenCV's Haar
// cascade (haarcascade_frontalface_default.xml, AM_HAAR_CASCADE) on the same frames.
//
// Frames: the annotated photos and dogs.jpg from tests/data/faces, each letterboxed (scaled
// to fit, centred, grey border) into 640x480 I420 once before timing. Our detector gets the
// YUV planes (it reads chroma for skin); the cascade gets the luma plane, as it would in the
// firmware. Each iteration runs one frame, cycling through all of them. Our detector is given
// the landmark cascade as the tracker gives it: it verifies the windows of a grey frame
// (einstein.jpg; DetectorParams::grayFallback), which BM_OursGreyFrame times alone.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "clip_frames.h"
#include "core/image_io.h"
#include "motion_map.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"

#ifdef AM_HAVE_OPENCV
#include <opencv2/core/utility.hpp>
#include <opencv2/objdetect.hpp>
#endif

namespace {

using namespace am;
using namespace am::vision;

const char* kImages[] = {"2007_007763.jpg", "2008_001009.jpg",      "2008_001322.jpg",
                         "2008_002079.jpg", "breakingbad_half.jpg", "einstein.jpg",
                         "dogs.jpg"};

// Nearest-neighbour letterbox into 640x480 RGB.
RgbImage letterbox(const RgbImage& src) {
    RgbImage out;
    out.width = 640;
    out.height = 480;
    out.pixels.assign(640 * 480 * 3, 110);
    const double s = std::min(640.0 / src.width, 480.0 / src.height);
    const int w = static_cast<int>(src.width * s), h = static_cast<int>(src.height * s);
    const int ox = (640 - w) / 2, oy = (480 - h) / 2;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int sx = std::min(src.width - 1, static_cast<int>(x / s));
            const int sy = std::min(src.height - 1, static_cast<int>(y / s));
            const uint8_t* p = src.row(sy) + 3 * sx;
            uint8_t* q = out.row(oy + y) + 3 * (ox + x);
            q[0] = p[0];
            q[1] = p[1];
            q[2] = p[2];
        }
    return out;
}

const std::vector<Yuv420Image>& frames() {
    static const std::vector<Yuv420Image> all = [] {
        std::vector<Yuv420Image> v;
        for (const char* name : kImages) {
            auto rgb = loadRgb(std::string(AM_TEST_DATA_DIR) + "/faces/" + name);
            if (!rgb) {
                std::fprintf(stderr, "bench_detect: %s\n", rgb.error().c_str());
                continue;
            }
            Yuv420Image yuv;
            rgbToYuv420(letterbox(*rgb), yuv);
            v.push_back(std::move(yuv));
        }
        return v;
    }();
    return all;
}

// Runs our detector over `indices` of frames(), one per iteration. eigenCount 0: the default.
void runOurs(benchmark::State& state, int eigenCount, const std::vector<size_t>& indices) {
    const std::string assets = std::string(AM_SOURCE_DIR) + "/assets";
    DetectorParams params;
    if (eigenCount > 0) params.eigenCount = eigenCount;
    auto det = FaceDetector::load(assets + "/skin_ht.bin", assets + "/eigenfaces.bin", params);
    auto verifier = LandmarkDetector::load(assets + "/landmarks.bin");
    if (!det || !verifier || indices.empty()) {
        state.SkipWithError(!det        ? det.error().c_str()
                            : !verifier ? verifier.error().c_str()
                                        : "no frames");
        return;
    }
    std::array<Detection, 16> out;
    size_t i = 0;
    int64_t faces = 0, windows = 0;
    for (auto _ : state) {
        const int n = det->detect(frames()[indices[i]].view(), out, &*verifier);
        benchmark::DoNotOptimize(n);
        faces += n;
        windows += det->windowsScored();
        i = (i + 1) % indices.size();
    }
    state.counters["faces/frame"] =
        benchmark::Counter(static_cast<double>(faces), benchmark::Counter::kAvgIterations);
    state.counters["windows/frame"] =
        benchmark::Counter(static_cast<double>(windows), benchmark::Counter::kAvgIterations);
}

// state.range(0): eigenfaces used (0: the default, DetectorParams::eigenCount).
void BM_OursHtSkinEigenfaces(benchmark::State& state) {
    std::vector<size_t> all(frames().size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    runOurs(state, static_cast<int>(state.range(0)), all);
}
BENCHMARK(BM_OursHtSkinEigenfaces)->Arg(0)->Arg(70)->Unit(benchmark::kMillisecond);

// The grey frame alone (einstein.jpg): no skin, the whole frame scanned and its best windows
// verified by their landmarks.
void BM_OursGreyFrame(benchmark::State& state) {
    std::vector<size_t> grey;
    for (size_t i = 0; i < frames().size(); ++i)
        if (std::string(kImages[i]) == "einstein.jpg") grey.push_back(i);
    runOurs(state, 0, grey);
}
BENCHMARK(BM_OursGreyFrame)->Unit(benchmark::kMillisecond);

// A grey video's SEARCH frame as the tracker runs it: the motion map updated, then the
// detector searching where the picture moves. Frames 15..29 of the independent grey clip
// (tests/data/independent_clips/shimkus_grey.mp4), where the turning face has made its blob;
// each iteration is one frame, the map carried from frame to frame (one cycle through the 15
// frames starts the map again, as a gap in time does).
void BM_OursGreyVideoFrame(benchmark::State& state) {
    std::string error;
    static const std::vector<Yuv420Image> clip =
        test::readClip(std::string("file:") + AM_TEST_DATA_DIR +
                           "/independent_clips/shimkus_grey.mp4?pace=consumer",
                       error, 30);
    const std::string assets = std::string(AM_SOURCE_DIR) + "/assets";
    auto det = FaceDetector::load(assets + "/skin_ht.bin", assets + "/eigenfaces.bin", {});
    auto verifier = LandmarkDetector::load(assets + "/landmarks.bin");
    if (!det || !verifier || clip.size() < 30) {
        state.SkipWithError(!det        ? det.error().c_str()
                            : !verifier ? verifier.error().c_str()
                                        : "no clip");
        return;
    }
    MotionMap motion;
    constexpr int64_t kFrameUs = 33'333;
    for (size_t i = 0; i < 15; ++i)
        motion.update(clip[i].y.view(), 4, static_cast<int64_t>(i) * kFrameUs);
    std::array<Detection, 4> out;
    size_t i = 15;
    int64_t t = 15 * kFrameUs, faces = 0, windows = 0;
    for (auto _ : state) {
        motion.update(clip[i].y.view(), 4, t);
        const int n = det->detect(clip[i].view(), out, &*verifier, &motion);
        benchmark::DoNotOptimize(n);
        faces += n;
        windows += det->windowsScored();
        t += kFrameUs;
        if (++i == clip.size()) i = 15, t += 1'000'000;
    }
    state.counters["faces/frame"] =
        benchmark::Counter(static_cast<double>(faces), benchmark::Counter::kAvgIterations);
    state.counters["windows/frame"] =
        benchmark::Counter(static_cast<double>(windows), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_OursGreyVideoFrame)->Unit(benchmark::kMillisecond);

// The motion map's update alone, on a 640x480 luma plane.
void BM_MotionMapUpdate(benchmark::State& state) {
    const Yuv420Image& frame = frames().front();
    MotionMap motion;
    int64_t t = 0;
    for (auto _ : state) {
        motion.update(frame.y.view(), 4, t);
        benchmark::DoNotOptimize(motion.mask().data());
        t += 33'333;
    }
}
BENCHMARK(BM_MotionMapUpdate)->Unit(benchmark::kMicrosecond);

#ifdef AM_HAVE_OPENCV
void haar(benchmark::State& state, int minSize, int threads) {
    cv::setNumThreads(threads);  // 0: OpenCV's default pool; 1: one core, as our detector
    cv::CascadeClassifier cascade;
    if (!cascade.load(AM_HAAR_CASCADE) || frames().empty()) {
        state.SkipWithError("cannot load " AM_HAAR_CASCADE);
        return;
    }
    size_t i = 0;
    int64_t faces = 0;
    std::vector<cv::Rect> rects;
    for (auto _ : state) {
        const Yuv420Image& f = frames()[i];
        const cv::Mat y(f.y.height(), f.y.width(), CV_8U, const_cast<uint8_t*>(f.y.data()),
                        static_cast<size_t>(f.y.stride()));
        cascade.detectMultiScale(y, rects, 1.1, 3, 0, cv::Size(minSize, minSize));
        faces += static_cast<int64_t>(rects.size());
        i = (i + 1) % frames().size();
    }
    state.counters["faces/frame"] =
        benchmark::Counter(static_cast<double>(faces), benchmark::Counter::kAvgIterations);
}
void BM_OpenCvHaarDefault(benchmark::State& state) {
    haar(state, 0, 0);
}
void BM_OpenCvHaarOneThread(benchmark::State& state) {
    haar(state, 0, 1);
}
void BM_OpenCvHaarMinSize40OneThread(benchmark::State& state) {
    haar(state, 40, 1);
}
BENCHMARK(BM_OpenCvHaarDefault)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OpenCvHaarOneThread)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvHaarMinSize40OneThread)->Unit(benchmark::kMillisecond);
#endif

}  // namespace
