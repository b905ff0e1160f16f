// The synthetic camera (hal synthetic:SCENARIO.toml) and its head
// (hal/src/synthetic/synthetic_head.h): the fit to the photo, the truth's geometry against the
// pinhole model, and rendered frames (Mesa llvmpipe on the host) against the photo and the truth.
// Renders are left in <build>/test-scratch/synthetic_*/ for inspection.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "alloc_counter.h"
#include "core/image_io.h"
#include "hal/camera.h"
#include "process.h"
#include "synthetic/synthetic_head.h"
#include "test_data.h"

namespace am::hal {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets/avatar";
const std::string kPhoto = test::dataPath("faces/breakingbad_half.jpg");
const std::string kPts = test::dataPath("faces/breakingbad_half.pts");

struct Fixture {
    RgbImage photo;
    Landmarks68 pts;
    std::unique_ptr<SyntheticHead> head;
};

const Fixture& fixture() {
    static Fixture f = [] {
        Fixture x;
        auto photo = loadRgb(kPhoto);
        auto pts = loadPts(kPts);
        if (photo && pts) {
            x.photo = std::move(*photo);
            x.pts = *pts;
            auto head = SyntheticHead::build(kAssets, x.photo, x.pts);
            if (head) x.head = std::make_unique<SyntheticHead>(std::move(*head));
        }
        return x;
    }();
    return f;
}

// A scenario file in a scratch folder using the breakingbad photo.
std::string writeScenario(const std::string& dir, int w, int h, double fps, double focal,
                          const std::string& keys) {
    const std::string path = dir + "/scenario.toml";
    std::ofstream out(path);
    out << "texture = \"" << kPhoto << "\"\nlandmarks = \"" << kPts << "\"\nwidth = " << w
        << "\nheight = " << h << "\nfps = " << fps << "\nfocal_px = " << focal << "\n"
        << keys;
    return path;
}

struct Clip {
    std::vector<RgbImage> frames;
    std::vector<std::vector<std::string>> truth;  // rows, split at commas, header first
    long delivered = 0;                           // frames captured, kept or not
};

std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.push_back("");
    return out;
}

// Runs a scenario through the camera to its end; empty reason: ok.
std::string runClip(const std::string& scenario, const std::string& truthPath, Clip& clip,
                    bool keepFrames = true) {
    hal::CameraConfig config;
    config.truthCsv = truthPath;
    auto cam = hal::openCamera("synthetic:" + scenario, config);
    if (!cam) return cam.error();
    if (auto s = (*cam)->start(); !s) return s.error();
    long n = 0;
    for (;;) {
        FrameRef frame;
        const hal::CaptureStatus st = (*cam)->capture(frame, 5000);
        if (st == hal::CaptureStatus::EndOfStream) break;
        if (st != hal::CaptureStatus::Ok) return "capture: " + (*cam)->error();
        ++n;
        if (keepFrames) {
            RgbImage rgb;
            frameToRgb(*frame, rgb);
            clip.frames.push_back(std::move(rgb));
        }
    }
    clip.delivered = n;
    (*cam)->stop();
    cam->reset();
    std::ifstream in(truthPath);
    std::string line;
    while (std::getline(in, line)) clip.truth.push_back(splitCsv(line));
    if (!keepFrames) clip.frames.resize(static_cast<size_t>(n));  // counted, not kept
    return "";
}

Eigen::Vector2d truthPoint(const std::vector<std::string>& row, Feature f) {
    const int c = 9 + 2 * static_cast<int>(f);
    return {std::stod(row[static_cast<size_t>(c)]), std::stod(row[static_cast<size_t>(c + 1)])};
}

double grey(const RgbImage& img, int x, int y) {
    const uint8_t* p = img.row(y) + 3 * x;
    return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

double bilinearGrey(const RgbImage& img, double x, double y) {
    const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, img.width - 2);
    const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, img.height - 2);
    const double ax = std::clamp(x - x0, 0.0, 1.0), ay = std::clamp(y - y0, 0.0, 1.0);
    return (1 - ay) * ((1 - ax) * grey(img, x0, y0) + ax * grey(img, x0 + 1, y0)) +
           ay * ((1 - ax) * grey(img, x0, y0 + 1) + ax * grey(img, x0 + 1, y0 + 1));
}

TEST(SyntheticHead, FitsThePhotoLandmarks) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.head);
    std::printf("fit: rms %.2f px, max %.2f px (photo face %.0f px wide), %.3f photo px/mm\n",
                f.head->fitRmsPx(), f.head->fitMaxPx(), f.pts[16].x() - f.pts[0].x(),
                f.head->photoPxPerMm());
    EXPECT_LT(f.head->fitRmsPx(), 2.0);
    EXPECT_LT(f.head->fitMaxPx(), 6.0);
    EXPECT_GE(f.head->fitPoints(), 60);
    // Real size: 63 mm between the eye centres.
    const auto p = f.head->featurePoints({});
    const Vec3 r = 0.25 * (p[0] + p[1] + p[2] + p[3]), l = 0.25 * (p[4] + p[5] + p[6] + p[7]);
    EXPECT_NEAR((l - r).norm(), 63.0, 3.0);
    EXPECT_GT(l.x(), r.x());  // the subject's left is +x
    // Head frame origin: 90 mm behind the nose tip, at eye height, on the mid-plane.
    EXPECT_NEAR(p[16].z(), -90.0, 0.5);
    EXPECT_NEAR(0.5 * (l + r).y(), 0.0, 0.5);
}

TEST(SyntheticHead, TruthFollowsThePinholeModel) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.head);
    const double focal = 300;
    const int w = 320, h = 240;
    const Vec3 nose = f.head->featurePoints({})[static_cast<int>(Feature::NoseTip)];
    for (double yaw : {-30.0, 0.0, 30.0}) {
        const Pose pose = Pose::fromEuler({yaw, 0, 0}, Vec3(0, 0, 600));
        const auto pts = f.head->project(pose, {}, focal, w, h);
        // By hand: Ry(yaw) on the nose, then the pinhole.
        const double a = yaw * M_PI / 180;
        const Vec3 c(std::cos(a) * nose.x() + std::sin(a) * nose.z(), nose.y(),
                     -std::sin(a) * nose.x() + std::cos(a) * nose.z() + 600);
        const double u = focal * c.x() / c.z() + (w - 1) / 2.0;
        EXPECT_NEAR(pts[static_cast<int>(Feature::NoseTip)].x(), u, 1e-6);
        if (yaw < 0) {
            EXPECT_GT(u, (w - 1) / 2.0 + 15);  // turned toward the subject's left: image right
        } else if (yaw > 0) {
            EXPECT_LT(u, (w - 1) / 2.0 - 15);
        }
    }
}

TEST(SyntheticHead, ExpressionsMoveTheirFeaturesByMillimetres) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.head);
    const auto rest = f.head->featurePoints({});
    auto delta = [&](const HeadExpression& e, Feature ft) {
        return Vec3(f.head->featurePoints(e)[static_cast<int>(ft)] - rest[static_cast<int>(ft)]);
    };
    const Vec3 lip = delta({.mouthOpen = 1}, Feature::LipBottom);
    std::printf("mouth_open 1: lip_bottom moves %.2f mm down\n", lip.y());
    EXPECT_GT(lip.y(), 8.0);
    EXPECT_LT(lip.y(), 20.0);
    EXPECT_LT(std::abs(delta({.mouthOpen = 1}, Feature::LipTop).y()), 4.0);
    EXPECT_LT(delta({.smile = 1}, Feature::MouthLeft).y(), -2.0);  // corners up
    EXPECT_GT(delta({.smile = 1}, Feature::MouthLeft).x(), 2.0);   // and out
    EXPECT_LT(delta({.browsUp = 1}, Feature::RBrowInner).y(), -5.0);
    // Closed: the lids meet (the photo's eyes may be narrow, so the motion is what is left).
    for (auto [top, bottom] : {std::pair{Feature::REyeTop, Feature::REyeBottom},
                               std::pair{Feature::LEyeTop, Feature::LEyeBottom}}) {
        const auto shut = f.head->featurePoints({.eyesClosed = 1});
        const double open = rest[static_cast<int>(bottom)].y() - rest[static_cast<int>(top)].y();
        const double closed = shut[static_cast<int>(bottom)].y() - shut[static_cast<int>(top)].y();
        std::printf("eye opening %.2f mm -> %.2f mm closed\n", open, closed);
        EXPECT_GT(delta({.eyesClosed = 1}, top).y(), 0.0);
        EXPECT_LT(closed, std::max(0.8, 0.4 * open));
    }
    EXPECT_LT(delta({.eyesClosed = 1}, Feature::MouthLeft).norm(), 0.5);  // only the eyes
}

// A frame at the photo's pose: its face, mapped onto the photo through the similarity that takes
// the truth's 17 points to the photo's, matches the photo (correlation of grey levels over the
// landmarks' box). Checks the texture and that the truth lands on the drawn features.
TEST(SyntheticCamera, FrameAtThePhotosPoseLooksLikeThePhoto) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.head);
    const std::string dir = test::scratchDir("synthetic_frontal");
    // At this depth the face is drawn at about the photo's scale.
    const double focal = 600, z = focal / f.head->photoPxPerMm();
    // Drawn as the photo saw it: the fit's rotation.
    Pose photoPose;
    photoPose.R = f.head->photoRotation();
    const EulerDeg e = photoPose.euler();
    std::printf("photo head pose: yaw %.1f pitch %.1f roll %.1f deg\n", e.yaw, e.pitch, e.roll);
    char keys[256];
    std::snprintf(
        keys, sizeof keys,
        "[[key]]\nt_s = 0\ntz_mm = %.1f\nyaw_deg = %.2f\npitch_deg = %.2f\nroll_deg = %.2f\n"
        "[[key]]\nt_s = 0.2\n",
        z, e.yaw, e.pitch, e.roll);
    Clip clip;
    ASSERT_EQ(runClip(writeScenario(dir, 640, 480, 10, focal, keys), dir + "/truth.csv", clip), "");
    ASSERT_EQ(clip.frames.size(), 2u);
    ASSERT_EQ(clip.truth.size(), 3u);
    ASSERT_TRUE(savePng(dir + "/frontal.png", clip.frames[0]));
    const auto& row = clip.truth[1];
    ASSERT_EQ(row[2], "TRACK");

    // Similarity image -> photo from the 17 truth points and the photo's feature points.
    Eigen::MatrixXd A(2 * kFeatureCount, 4);
    Eigen::VectorXd bvec(2 * kFeatureCount);
    for (int i = 0; i < kFeatureCount; ++i) {
        const Eigen::Vector2d q = truthPoint(row, static_cast<Feature>(i));
        const Ibug68Source s = kFeatureFromIbug68[static_cast<size_t>(i)];
        const Eigen::Vector2d p =
            0.5 * (f.pts[static_cast<size_t>(s.a)] + f.pts[static_cast<size_t>(s.b)]);
        A.row(2 * i) << q.x(), -q.y(), 1, 0;
        A.row(2 * i + 1) << q.y(), q.x(), 0, 1;
        bvec(2 * i) = p.x();
        bvec(2 * i + 1) = p.y();
    }
    const Eigen::Vector4d m = A.colPivHouseholderQr().solve(bvec);
    const double resid = std::sqrt((A * m - bvec).squaredNorm() / kFeatureCount);
    std::printf("truth -> photo similarity: scale %.3f, rms residual %.2f photo px\n",
                std::hypot(m(0), m(1)), resid);
    EXPECT_LT(resid, 5.0);  // the truth points sit where the photo's features are

    // Correlation over the inner face (inner corner of the right eye to the left eye's outer
    // corner, brows to lower lip): the part the photo shows at its pose.
    const double minX = truthPoint(row, Feature::REyeInner).x(),
                 maxX = truthPoint(row, Feature::LEyeOuter).x();
    const double minY = std::min(truthPoint(row, Feature::LBrowInner).y(),
                                 truthPoint(row, Feature::LBrowOuter).y());
    const double maxY = truthPoint(row, Feature::LipBottom).y();
    const RgbImage& img = clip.frames[0];
    std::vector<double> a, b;
    double se = 0;
    for (int y = static_cast<int>(minY); y <= static_cast<int>(maxY); ++y)
        for (int x = static_cast<int>(minX); x <= static_cast<int>(maxX); ++x) {
            const double px = m(0) * x - m(1) * y + m(2), py = m(1) * x + m(0) * y + m(3);
            a.push_back(grey(img, x, y));
            b.push_back(bilinearGrey(f.photo, px, py));
            se += (a.back() - b.back()) * (a.back() - b.back());
        }
    const double n = static_cast<double>(a.size());
    double ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
    double sab = 0, saa = 0, sbb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    const double corr = sab / std::sqrt(saa * sbb);
    const double psnr = 10 * std::log10(255.0 * 255.0 / (se / n));
    std::printf("frontal face crop (%zu px) vs photo: correlation %.3f, PSNR %.1f dB\n", a.size(),
                corr, psnr);
    // Measured 0.70 / 15.7 dB with llvmpipe (the weak-perspective texture seen in perspective
    // and shaded leaves a few pixels of misalignment); an unaligned texture gives ~0.
    EXPECT_GT(corr, 0.6);
    EXPECT_GT(psnr, 13.0);
}

// Turning: the drawn face moves the way the truth says; the rendered head's mean position
// (pixels that are not backdrop) follows the nose tip's truth.
TEST(SyntheticCamera, TruthMovesWithTheDrawnHead) {
    const std::string dir = test::scratchDir("synthetic_turn");
    Clip clip;
    ASSERT_EQ(runClip(writeScenario(dir, 320, 240, 10, 300,
                                    "[[key]]\nt_s = 0\ntz_mm = 600\nyaw_deg = -40\n"
                                    "[[key]]\nt_s = 0.8\nyaw_deg = 40\n"),
                      dir + "/truth.csv", clip),
              "");
    ASSERT_EQ(clip.frames.size(), 8u);
    for (size_t i : {0u, 4u, 7u})
        ASSERT_TRUE(savePng(dir + "/turn_" + std::to_string(i) + ".png", clip.frames[i]));
    const Eigen::Vector2d n0 = truthPoint(clip.truth[1], Feature::NoseTip);
    const Eigen::Vector2d n7 = truthPoint(clip.truth[8], Feature::NoseTip);
    EXPECT_GT(n0.x(), 159.5 + 20);  // yaw -40: toward the subject's left, image right
    EXPECT_LT(n7.x(), 159.5 - 20);
    // The nose tip is drawn brighter than the backdrop and the cheek shadows: at the truth
    // point the frame differs from the frontal frame's pixel there.
    auto skinAt = [](const RgbImage& img, const Eigen::Vector2d& p) {
        const uint8_t* px = img.row(static_cast<int>(std::lround(p.y()))) + 3 * std::lround(p.x());
        return px[0] > px[2] + 15;  // skin is redder than the blue-grey backdrop
    };
    for (size_t i = 0; i < 8; ++i)
        for (Feature ft :
             {Feature::NoseTip, Feature::LipBottom, Feature::MouthLeft, Feature::MouthRight})
            EXPECT_TRUE(skinAt(clip.frames[i], truthPoint(clip.truth[i + 1], ft)))
                << "frame " << i << " " << featureName(ft);
}

// The scenario extremes (yaw +-45, pitch +-25, roll +-25): the truth's points still land on
// the drawn skin. Frames kept for a look.
TEST(SyntheticCamera, ExtremePosesKeepTruthOnTheFace) {
    const std::string dir = test::scratchDir("synthetic_poses");
    Clip clip;
    ASSERT_EQ(runClip(writeScenario(dir, 320, 240, 1, 300,
                                    "[[key]]\nt_s = 0\ntz_mm = 600\nyaw_deg = 45\n"
                                    "[[key]]\nt_s = 1\nyaw_deg = -45\n"
                                    "[[key]]\nt_s = 2\nyaw_deg = 0\npitch_deg = 25\n"
                                    "[[key]]\nt_s = 3\npitch_deg = -25\n"
                                    "[[key]]\nt_s = 4\npitch_deg = 0\nroll_deg = 25\n"
                                    "[[key]]\nt_s = 5\nroll_deg = -25\n[[key]]\nt_s = 6\n"),
                      dir + "/truth.csv", clip),
              "");
    ASSERT_EQ(clip.frames.size(), 6u);
    const char* names[] = {"yaw+45", "yaw-45", "pitch+25", "pitch-25", "roll+25", "roll-25"};
    for (size_t i = 0; i < 6; ++i) {
        ASSERT_TRUE(savePng(dir + "/" + names[i] + ".png", clip.frames[i]));
        for (Feature ft : {Feature::NoseTip, Feature::LipBottom, Feature::LipTop}) {
            const Eigen::Vector2d p = truthPoint(clip.truth[i + 1], ft);
            const uint8_t* px =
                clip.frames[i].row(static_cast<int>(std::lround(p.y()))) + 3 * std::lround(p.x());
            EXPECT_GT(px[0], px[2] + 15) << names[i] << " " << featureName(ft);
        }
    }
    // pitch > 0 tilts the face down: the nose tip comes below the frontal position.
    EXPECT_GT(truthPoint(clip.truth[3], Feature::NoseTip).y(),
              truthPoint(clip.truth[4], Feature::NoseTip).y() + 20);
    // roll > 0 turns the head clockwise in the image: the left eye (image right) goes down.
    EXPECT_GT(truthPoint(clip.truth[5], Feature::LEyeOuter).y(),
              truthPoint(clip.truth[5], Feature::REyeOuter).y() + 10);
}

TEST(SyntheticCamera, LightGainScalesBrightness) {
    const std::string dir = test::scratchDir("synthetic_light");
    Clip clip;
    ASSERT_EQ(runClip(writeScenario(dir, 320, 240, 1, 300,
                                    "[[key]]\nt_s = 0\ntz_mm = 600\nlight = 1\n"
                                    "[[key]]\nt_s = 1\nlight = 0.5\n[[key]]\nt_s = 2\n"),
                      dir + "/truth.csv", clip),
              "");
    ASSERT_EQ(clip.frames.size(), 2u);
    const auto& row = clip.truth[1];
    const Eigen::Vector2d c = truthPoint(row, Feature::NoseTip);
    double s0 = 0, s1 = 0;
    for (int y = static_cast<int>(c.y()) - 20; y < static_cast<int>(c.y()) + 20; ++y)
        for (int x = static_cast<int>(c.x()) - 20; x < static_cast<int>(c.x()) + 20; ++x) {
            s0 += grey(clip.frames[0], x, y);
            s1 += grey(clip.frames[1], x, y);
        }
    std::printf("light 0.5: face brightness ratio %.3f\n", s1 / s0);
    EXPECT_NEAR(s1 / s0, 0.5, 0.06);
}

TEST(SyntheticCamera, LeaveReenterHasSearchRowsAndEveryFrame) {
    const std::string dir = test::scratchDir("synthetic_leave");
    const std::string scenario = test::dataPath("synthetic/leave_reenter.toml");
    Clip clip;
    ASSERT_EQ(runClip(scenario, dir + "/truth.csv", clip, false), "");
    const long expected = 8 * 15;  // duration * fps
    EXPECT_EQ(static_cast<long>(clip.frames.size()), expected);
    ASSERT_EQ(static_cast<long>(clip.truth.size()), expected + 1);
    long search = 0;
    for (size_t i = 1; i < clip.truth.size(); ++i) {
        const auto& r = clip.truth[i];
        EXPECT_EQ(r.size(), 9u + 2 * kFeatureCount);
        EXPECT_EQ(r[0], std::to_string(i - 1));
        if (r[2] == "SEARCH") ++search;
    }
    EXPECT_EQ(clip.truth[1][2], "TRACK");
    EXPECT_EQ(clip.truth.back()[2], "TRACK");
    EXPECT_GT(search, 20);
    std::printf("leave_reenter: %ld of %ld frames SEARCH\n", search, expected);
}

// Every frame of a turning, talking head comes out at both sizes. (How long a frame takes to
// render is a benchmark's question, not a test's.)
TEST(SyntheticCamera, DeliversEveryFrameAtBothSizes) {
    for (auto [w, h] : {std::pair{320, 240}, std::pair{640, 480}}) {
        const std::string dir = test::scratchDir("synthetic_time_" + std::to_string(w));
        Clip clip;
        ASSERT_EQ(runClip(writeScenario(dir, w, h, 30, w * 0.95,
                                        "[[key]]\nt_s = 0\ntz_mm = 600\n[[key]]\nt_s = 1\nyaw_deg "
                                        "= 40\nmouth_open = 1\n"),
                          dir + "/truth.csv", clip, false),
                  "");
        EXPECT_EQ(clip.delivered, 30) << w << "x" << h;
        EXPECT_EQ(clip.truth.size(), 31u) << "a header and one truth row per frame";
    }
}

// Each expression at rest pose changes the picture where it should (around its features)
// and hardly elsewhere; the frames are kept for a look.
TEST(SyntheticCamera, ExpressionsShowWhereTheyShould) {
    const std::string dir = test::scratchDir("synthetic_expressions");
    Clip clip;
    ASSERT_EQ(
        runClip(writeScenario(
                    dir, 320, 240, 1, 300,
                    "[[key]]\nt_s = 0\ntz_mm = 450\n"
                    "[[key]]\nt_s = 1\nmouth_open = 1\n"
                    "[[key]]\nt_s = 2\nmouth_open = 0\nsmile = 1\n"
                    "[[key]]\nt_s = 3\nsmile = 0\nbrows_up = 1\n"
                    "[[key]]\nt_s = 4\nbrows_up = 0\neyes_closed = 1\n"
                    "[[key]]\nt_s = 5\nyaw_deg = 30\neyes_closed = 0\nmouth_open = 1\nsmile = 0.5\n"
                    "[[key]]\nt_s = 6\n"),
                dir + "/truth.csv", clip),
        "");
    ASSERT_EQ(clip.frames.size(), 6u);
    const char* names[] = {"neutral",  "mouth_open",  "smile",
                           "brows_up", "eyes_closed", "turn30_mouth_smile"};
    for (size_t i = 0; i < 6; ++i)
        ASSERT_TRUE(savePng(dir + "/" + names[i] + ".png", clip.frames[i]));
    // Mean absolute grey difference to neutral in a box around a feature of the rest frame.
    auto diff = [&](size_t frame, Feature f, int r) {
        const Eigen::Vector2d c = truthPoint(clip.truth[1], f);
        double sum = 0;
        int n = 0;
        for (int y = static_cast<int>(c.y()) - r; y <= static_cast<int>(c.y()) + r; ++y)
            for (int x = static_cast<int>(c.x()) - r; x <= static_cast<int>(c.x()) + r; ++x, ++n)
                sum += std::abs(grey(clip.frames[frame], x, y) - grey(clip.frames[0], x, y));
        return sum / n;
    };
    struct Expect {
        size_t frame;
        Feature moved, still;
    };
    for (const Expect& e : {Expect{1, Feature::LipBottom, Feature::REyeTop},
                            Expect{2, Feature::MouthLeft, Feature::LBrowOuter},
                            Expect{3, Feature::LBrowInner, Feature::LipBottom},
                            Expect{4, Feature::LEyeTop, Feature::LipBottom}}) {
        const double moved = diff(e.frame, e.moved, 6), still = diff(e.frame, e.still, 6);
        std::printf("%s: %.1f grey levels at %s, %.1f at %s\n", names[e.frame], moved,
                    std::string(featureName(e.moved)).c_str(), still,
                    std::string(featureName(e.still)).c_str());
        EXPECT_GT(moved, 4.0) << names[e.frame];
        EXPECT_LT(still, 0.5 * moved) << names[e.frame];
    }
}

// Once warmed up, a captured frame (render, read back, I420, truth row) allocates nothing.
// A [[visitor]] is a second head drawn in the frames of its keys' span only, over the first
// head's picture without touching it, and the truth follows the nearer head while both are
// in view. Frames at t = 0.0 .. 2.9 s (10 fps); the visitor (another photo) at 1.0 .. 2.0 s.
TEST(SyntheticCamera, AVisitorIsDrawnInItsSpanAndTheTruthFollowsTheNearerHead) {
    const std::string dir = test::scratchDir("synthetic_visitor");
    const std::string keys = "[[key]]\nt_s = 0\ntx_mm = -100\ntz_mm = 700\n[[key]]\nt_s = 3\n";
    Clip alone, both;
    ASSERT_EQ(runClip(writeScenario(dir, 320, 240, 10, 300, keys), dir + "/alone.csv", alone), "");
    const std::string visitor = "[[visitor]]\ntexture = \"" +
                                test::dataPath("faces/2008_001322.jpg") + "\"\nlandmarks = \"" +
                                test::dataPath("faces/2008_001322_right.pts") +
                                "\"\n[[visitor.key]]\nt_s = 1\ntx_mm = 100\ntz_mm = 450\n"
                                "[[visitor.key]]\nt_s = 2\n";
    ASSERT_EQ(
        runClip(writeScenario(dir, 320, 240, 10, 300, keys + visitor), dir + "/both.csv", both),
        "");
    ASSERT_EQ(alone.frames.size(), 30u);
    ASSERT_EQ(both.frames.size(), 30u);
    ASSERT_EQ(both.truth.size(), 31u);
    // The first head's side (x < 150; the visitor's face starts at x ~ 180) and, outside
    // the visitor's span, every pixel: the same bytes as without the visitor.
    auto sameIn = [](const RgbImage& a, const RgbImage& b, int x1) {
        for (int y = 0; y < a.height; ++y)
            if (!std::equal(a.row(y), a.row(y) + 3 * x1, b.row(y))) return false;
        return true;
    };
    int differing = 0;
    for (size_t i = 0; i < 30; ++i) {
        const bool present = i >= 10 && i <= 20;
        EXPECT_TRUE(sameIn(alone.frames[i], both.frames[i], 150)) << "frame " << i;
        const bool same = sameIn(alone.frames[i], both.frames[i], 320);
        differing += !same;
        EXPECT_EQ(same, !present) << "frame " << i;
        const auto& row = both.truth[i + 1];
        ASSERT_EQ(row[2], "TRACK") << "frame " << i;
        EXPECT_NEAR(std::stod(row[8]), present ? 450 : 700, 1e-6) << "frame " << i;
    }
    EXPECT_EQ(differing, 11);
}

TEST(SyntheticCamera, CaptureAllocatesNothingPerFrame) {
    const std::string dir = test::scratchDir("synthetic_alloc");
    hal::CameraConfig config;
    config.truthCsv = dir + "/truth.csv";
    auto cam = hal::openCamera(
        "synthetic:" +
            writeScenario(dir, 320, 240, 10, 300,
                          "[[key]]\nt_s = 0\n[[key]]\nt_s = 2\nyaw_deg = 30\nsmile = 1\n"),
        config);
    ASSERT_TRUE(cam.ok()) << cam.error();
    ASSERT_TRUE((*cam)->start().ok());
    FrameRef frame;
    for (int i = 0; i < 3; ++i) ASSERT_EQ((*cam)->capture(frame, 5000), hal::CaptureStatus::Ok);
    frame.reset();
    const long before = test::allocations();
    for (int i = 0; i < 10; ++i) {
        ASSERT_EQ((*cam)->capture(frame, 5000), hal::CaptureStatus::Ok);
        frame.reset();
    }
    EXPECT_EQ(test::allocations() - before, 0);
}

TEST(SyntheticCamera, OtherCamerasRefuseTruthCsv) {
    hal::CameraConfig config;
    config.truthCsv = test::scratchDir("synthetic_refuse") + "/truth.csv";
    auto cam = hal::openCamera("file:" + test::dataPath("faces/einstein.jpg"), config);
    ASSERT_FALSE(cam.ok());
    EXPECT_NE(cam.error().find("--truth-csv"), std::string::npos) << cam.error();
    EXPECT_EQ(cam.error().find('\n'), std::string::npos);
}

// The real program: the truth CSV's header is the track CSV's, one truth row per frame.
TEST(SyntheticCamera, ProgramWritesTruthWithTheTrackColumns) {
    const std::string dir = test::scratchDir("synthetic_program");
    const std::string scenario = writeScenario(
        dir, 320, 240, 15, 300, "[[key]]\nt_s = 0\ntz_mm = 600\n[[key]]\nt_s = 1\nyaw_deg = 20\n");
    const test::ProcessResult r =
        test::runProcess({AM_MIRROR_EXE, "--camera", "synthetic:" + scenario, "--display", "none",
                          "--truth-csv", dir + "/truth.csv", "--track-csv", dir + "/track.csv"},
                         120);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::ifstream truth(dir + "/truth.csv"), track(dir + "/track.csv");
    std::string th, kh, line;
    std::getline(truth, th);
    std::getline(track, kh);
    EXPECT_EQ(th, kh);
    long rows = 0;
    while (std::getline(truth, line)) ++rows;
    EXPECT_EQ(rows, 15);
    const test::ProcessResult bad =
        test::runProcess({AM_MIRROR_EXE, "--camera", "file:" + test::dataPath("faces/einstein.jpg"),
                          "--display", "none", "--truth-csv", dir + "/x.csv"},
                         60);
    EXPECT_NE(bad.exitCode, 0);
    EXPECT_NE(bad.err.find("--truth-csv"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace am::hal
