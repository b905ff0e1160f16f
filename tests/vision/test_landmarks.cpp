// 68-point landmarks (vision/landmarks.h) on the real labelled photos of tests/data/faces,
// held out honestly: leave-one-image-out (the 4 PASCAL photos of dlib's XML, breakingbad and
// einstein are the 6 images; each fold trains on the other 5), fitted from the landmark box
// moved by a fixed set of offsets and from our FaceDetector's box where it finds the face.
// NME = mean point error / distance between the outer eye corners (points 36 and 45).
//
// The folds train with fewer random boxes than the shipped model (kFoldPerturbations, to
// keep this file fast under ASan and qemu), so they are a little worse than the shipped
// cascade would be on unseen faces; the shipped model's own leave-one-out figures (avatar-tool
// train-landmarks --loo) are in assets/README-vision.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "asset_file.h"
#include "core/image_io.h"
#include "test_data.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"
#include "vision/skin_labels.h"

namespace am::vision {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";
constexpr int kFoldPerturbations = 16;

struct Photo {
    LabelledImage labels;
    GrayImage grey;
    Yuv420Image yuv;
};

const std::vector<Photo>& photos() {
    static const std::vector<Photo> all = [] {
        std::vector<Photo> out;
        std::vector<LabelledImage> images;
        if (auto xml = loadDlibXml(test::dataPath("faces/training_with_face_landmarks.xml")))
            images = *xml;
        for (const char* pts : {"faces/breakingbad_half.pts", "faces/einstein.pts"})
            if (auto li = loadPts(test::dataPath(pts))) images.push_back(*li);
        for (const LabelledImage& li : images) {
            Photo p;
            p.labels = li;
            auto rgb = loadRgb(li.path);
            if (!rgb) continue;
            rgbToYuv420(*rgb, p.yuv);
            const GrayView y = p.yuv.view().y;
            p.grey.resize(y.width(), y.height());
            for (int r = 0; r < y.height(); ++r) std::copy_n(y.row(r), y.width(), p.grey.row(r));
            out.push_back(std::move(p));
        }
        return out;
    }();
    return all;
}

Shape68 toShape(const LabelledFace& f) {
    Shape68 s;
    for (int n = 0; n < 68; ++n) s[n] = {f.points[n][0], f.points[n][1]};
    return s;
}

// The detector-like boxes every held-out face is fitted from: (dx, dy, scale) as shares of
// its landmark box. Centred, four 10% shifts, 10% smaller and larger, two diagonal mixes.
// clang-format off
constexpr float kOffsets[][3] = {{0, 0, 1},     {0.1f, 0, 1}, {-0.1f, 0, 1},         {0, 0.1f, 1},
                                 {0, -0.1f, 1}, {0, 0, 0.9f}, {0, 0, 1.1f},          {0.07f, 0.07f, 1.1f},
                                 {-0.07f, 0.07f, 0.9f}};
// clang-format on

Box offsetBox(const Box& lb, const float o[3]) {
    Box b;
    b.w = static_cast<int>(std::lround(static_cast<float>(lb.w) * o[2]));
    b.h = static_cast<int>(std::lround(static_cast<float>(lb.h) * o[2]));
    b.x = static_cast<int>(std::lround(static_cast<float>(lb.x) +
                                       0.5f * static_cast<float>(lb.w - b.w) +
                                       o[0] * static_cast<float>(lb.w)));
    b.y = static_cast<int>(std::lround(static_cast<float>(lb.y) +
                                       0.5f * static_cast<float>(lb.h - b.h) +
                                       o[1] * static_cast<float>(lb.h)));
    return b;
}

float iou(const Box& a, const Box& b) {
    const int x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
    const int x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
    const float inter =
        static_cast<float>(std::max(0, x1 - x0)) * static_cast<float>(std::max(0, y1 - y0));
    const float uni = static_cast<float>(a.w * a.h + b.w * b.h) - inter;
    return uni > 0 ? inter / uni : 0.0f;
}

// NME per point group, accumulated over fits.
struct Groups {
    static constexpr int kCount = 7;
    static constexpr const char* kNames[kCount] = {"all",   "eyes", "brows",   "nose",
                                                   "mouth", "jaw",  "features"};
    double sum[kCount] = {};
    int fits = 0;

    void add(const Shape68& est, const Shape68& truth) {
        auto range = [&](int a, int b) {
            std::vector<int> idx;
            for (int i = a; i <= b; ++i) idx.push_back(i);
            return landmarkNme(est, truth, idx);
        };
        sum[0] += landmarkNme(est, truth);
        sum[1] += range(36, 47);
        sum[2] += range(17, 26);
        sum[3] += range(27, 35);
        sum[4] += range(48, 67);
        sum[5] += range(0, 16);
        const auto fe = featurePoints(est), ft = featurePoints(truth);
        const float iod = (truth[36] - truth[45]).norm();
        double f = 0;
        for (int k = 0; k < kFeatureCount; ++k) f += (fe[k] - ft[k]).norm();
        sum[6] += f / kFeatureCount / iod;
        ++fits;
    }
    void add(const Groups& g) {
        for (int i = 0; i < kCount; ++i) sum[i] += g.sum[i];
        fits += g.fits;
    }
    double nme(int i) const { return fits ? sum[i] / fits : 0.0; }
};

// One model per held-out image, trained once for the whole file.
struct Fold {
    LandmarkDetector model;
    bool ok = false;
};
std::vector<Fold>& folds() {
    static std::vector<Fold> all = [] {
        std::vector<Fold> out(photos().size());
        LandmarkTrainParams params;
        params.perturbations = kFoldPerturbations;
        for (size_t held = 0; held < photos().size(); ++held) {
            std::vector<LabelledImage> train;
            for (size_t j = 0; j < photos().size(); ++j)
                if (j != held) train.push_back(photos()[j].labels);
            auto m = trainLandmarks(train, params);
            if (!m) {
                ADD_FAILURE() << m.error();
                continue;
            }
            out[held].model = std::move(*m);
            out[held].ok = true;
        }
        return out;
    }();
    return all;
}

std::string shortName(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

void report(const char* what, const Groups& g) {
    std::printf("%-44s %3d fits  NME", what, g.fits);
    for (int i = 0; i < Groups::kCount; ++i) std::printf("  %s %.4f", Groups::kNames[i], g.nme(i));
    std::printf("\n");
}

// The same folds from our FaceDetector's boxes, where it finds the face (IoU >= 0.5).
void checkFromDetectorBoxes() {
    auto detector = FaceDetector::load(kAssets + "/skin_ht.bin", kAssets + "/eigenfaces.bin", {});
    ASSERT_TRUE(detector.ok()) << detector.error();
    Groups total;
    int found = 0, faces = 0, good = 0;
    std::array<Detection, 16> dets;
    for (size_t held = 0; held < photos().size(); ++held) {
        ASSERT_TRUE(folds()[held].ok);
        const int n = detector->detect(photos()[held].yuv.view(), dets);
        for (const LabelledFace& f : photos()[held].labels.faces) {
            ++faces;
            const Box lb = f.landmarkBox();
            int best = -1;
            for (int i = 0; i < n; ++i)
                if (iou(dets[i].box, lb) >= 0.5f &&
                    (best < 0 || iou(dets[i].box, lb) > iou(dets[best].box, lb)))
                    best = i;
            if (best < 0) continue;
            ++found;
            Shape68 est;
            ASSERT_TRUE(
                folds()[held].model.fit(photos()[held].grey.view(), dets[best].box, est).ok());
            total.add(est, toShape(f));
            good += landmarkNme(est, toShape(f)) < 0.12f;
            std::printf("  %s face %d,%d %dx%d: detector box %d,%d %dx%d (IoU %.2f), NME %.4f\n",
                        shortName(photos()[held].labels.path).c_str(), lb.x, lb.y, lb.w, lb.h,
                        dets[best].box.x, dets[best].box.y, dets[best].box.w, dets[best].box.h,
                        iou(dets[best].box, lb), landmarkNme(est, toShape(f)));
        }
    }
    std::printf("detector found %d of %d labelled faces\n", found, faces);
    report("leave-one-image-out, detector boxes", total);
    std::printf("fits with NME < 0.12: %d of %d\n", good, found);
    testing::Test::RecordProperty("detector_faces", found);
    testing::Test::RecordProperty("nme_detector", std::to_string(total.nme(0)));
    // Measured 2026-12-12: 8 faces found; 6 fitted well (NME 0.053..0.101); two detector
    // boxes are off by far more than the cascade was trained for (2008_002079: 37% of the
    // face width to the left, NME 0.52; breakingbad: 27% right and 9% up, NME 0.50), so
    // the mean is 0.18.
    ASSERT_GE(found, 7);
    EXPECT_GE(good, 6);
    EXPECT_LT(total.nme(0), 0.2);
}

// One test for both box sources, so that the 6 folds are trained once per process (ctest
// runs every test in its own process).
TEST(Landmarks, LeaveOneImageOutFromPerturbedAndDetectorBoxes) {
    ASSERT_EQ(photos().size(), 6u);
    Groups total;
    std::vector<std::pair<std::string, Groups>> perImage;
    for (size_t held = 0; held < photos().size(); ++held) {
        ASSERT_TRUE(folds()[held].ok);
        LandmarkDetector& model = folds()[held].model;
        Groups g;
        for (const LabelledFace& f : photos()[held].labels.faces) {
            const Shape68 truth = toShape(f);
            for (const auto& o : kOffsets) {
                Shape68 est;
                ASSERT_TRUE(
                    model.fit(photos()[held].grey.view(), offsetBox(f.landmarkBox(), o), est).ok());
                g.add(est, truth);
            }
        }
        report(shortName(photos()[held].labels.path).c_str(), g);
        total.add(g);
        perImage.emplace_back(shortName(photos()[held].labels.path), g);
    }
    report("leave-one-image-out, perturbed landmark boxes", total);
    for (int i = 0; i < Groups::kCount; ++i)
        RecordProperty(std::string("nme_") + Groups::kNames[i], std::to_string(total.nme(i)));
    // The mean shape in the box, for scale: what the cascade improves on.
    Groups start;
    for (size_t held = 0; held < photos().size(); ++held)
        for (const LabelledFace& f : photos()[held].labels.faces)
            for (const auto& o : kOffsets)
                start.add(folds()[held].model.meanShapeIn(offsetBox(f.landmarkBox(), o)),
                          toShape(f));
    report("(mean shape in the same boxes)", start);

    // Bounds a little above what was measured (2026-12-12, these 16-box folds: all 0.083,
    // eyes 0.064, brows 0.086, nose 0.085, mouth 0.071, jaw 0.106, features 0.073; the mean
    // shape 0.31). The target is all <= 0.08: not met by these folds; the shipped
    // training (40 boxes per face copy) measures 0.073 leave-one-out (README-vision.md).
    EXPECT_LT(total.nme(0), 0.09);
    EXPECT_LT(total.nme(1), 0.07);
    EXPECT_LT(total.nme(2), 0.095);
    EXPECT_LT(total.nme(3), 0.095);
    EXPECT_LT(total.nme(4), 0.08);
    EXPECT_LT(total.nme(5), 0.115);
    EXPECT_LT(total.nme(6), 0.08);
    EXPECT_LT(total.nme(0), 0.5 * start.nme(0));
    // The PASCAL photos (18 of the 20 faces) each stay near the overall figure; breakingbad
    // (a strongly turned, tilted face with glasses, unlike the 19 others) is the worst case.
    for (const auto& [name, g] : perImage) {
        if (name == "breakingbad_half.jpg")
            EXPECT_LT(g.nme(0), 0.25) << name;
        else
            EXPECT_LT(g.nme(0), 0.12) << name;
    }
    checkFromDetectorBoxes();
}

TEST(Landmarks, ShippedModelFitsItsTrainingPhotos) {
    // Not held out (the asset was trained on all 20 faces): a check that the shipped file is
    // the trained cascade, not a measure of accuracy.
    auto model = LandmarkDetector::load(kAssets + "/landmarks.bin");
    ASSERT_TRUE(model.ok()) << model.error();
    Groups g;
    for (const Photo& p : photos())
        for (const LabelledFace& f : p.labels.faces)
            for (const auto& o : kOffsets) {
                Shape68 est;
                ASSERT_TRUE(model->fit(p.grey.view(), offsetBox(f.landmarkBox(), o), est).ok());
                g.add(est, toShape(f));
            }
    report("shipped model on its training faces", g);
    EXPECT_LT(g.nme(0), 0.02);  // measured 0.0098
}

TEST(Landmarks, LoadErrorsAreOneLineNamingTheFile) {
    const std::string dir = test::scratchDir("landmarks-load");
    auto expectOneLine = [](const Result<LandmarkDetector>& r, const std::string& path,
                            const std::string& why) {
        ASSERT_FALSE(r.ok());
        EXPECT_EQ(r.error().find('\n'), std::string::npos) << r.error();
        EXPECT_EQ(r.error().rfind(path, 0), 0u) << r.error();
        EXPECT_NE(r.error().find(why), std::string::npos) << r.error();
    };
    expectOneLine(LandmarkDetector::load(dir + "/missing.bin"), dir + "/missing.bin",
                  "cannot open");

    std::ifstream in(kAssets + "/landmarks.bin", std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 1000u);
    auto write = [&](const std::string& name, std::span<const uint8_t> data) {
        const std::string path = dir + "/" + name;
        std::ofstream(path, std::ios::binary)
            .write(reinterpret_cast<const char*>(data.data()),
                   static_cast<std::streamsize>(data.size()));
        return path;
    };
    const std::string truncated = write("truncated.bin", std::span(bytes).first(bytes.size() / 2));
    expectOneLine(LandmarkDetector::load(truncated), truncated, "truncated");
    std::vector<uint8_t> flipped = bytes;
    flipped[bytes.size() / 3] ^= 0x40;
    const std::string corrupt = write("corrupt.bin", flipped);
    expectOneLine(LandmarkDetector::load(corrupt), corrupt, "checksum");
    // A valid container around a payload that is not a model: the payload parser names it.
    const std::vector<uint8_t> junk(100, 0x7f);
    const std::string garbage =
        write("garbage.bin", packAsset(LandmarkDetector::kKind, LandmarkDetector::kVersion, junk));
    expectOneLine(LandmarkDetector::load(garbage), garbage, "landmark model");
    const std::string skin = kAssets + "/skin_ht.bin";  // another asset kind
    expectOneLine(LandmarkDetector::load(skin), skin, "wrong asset kind");
    // Every truncation of the payload fails inside the parser, never reads past the end.
    auto payload = unpackAsset(bytes, LandmarkDetector::kKind, LandmarkDetector::kVersion, "x");
    ASSERT_TRUE(payload.ok());
    for (size_t n = 0; n < payload->size(); n += 997)
        EXPECT_FALSE(LandmarkDetector::fromBytes(std::span(*payload).first(n), "x").ok()) << n;
}

TEST(Landmarks, SavedModelReloadsToTheSameFit) {
    auto model = LandmarkDetector::load(kAssets + "/landmarks.bin");
    ASSERT_TRUE(model.ok()) << model.error();
    const std::string path = test::scratchDir("landmarks-save") + "/lm.bin";
    ASSERT_TRUE(model->save(path).ok());
    auto again = LandmarkDetector::load(path);
    ASSERT_TRUE(again.ok()) << again.error();
    const Photo& p = photos()[4];  // breakingbad
    const Box box = p.labels.faces[0].landmarkBox();
    Shape68 a, b;
    ASSERT_TRUE(model->fit(p.grey.view(), box, a).ok());
    ASSERT_TRUE(again->fit(p.grey.view(), box, b).ok());
    for (int i = 0; i < 68; ++i) EXPECT_EQ(a[i], b[i]) << i;
}

TEST(Landmarks, BoxesOutsideTheImageOrTooSmallFail) {
    auto model = LandmarkDetector::load(kAssets + "/landmarks.bin");
    ASSERT_TRUE(model.ok()) << model.error();
    const GrayView grey = photos()[0].grey.view();  // 500 x 375
    Shape68 s;
    for (const Box& b :
         {Box{600, 100, 80, 80}, Box{-200, -200, 80, 80}, Box{-50, 100, 80, 80},
          Box{100, 340, 80, 80}, Box{10, 10, 0, 40}, Box{10, 10, 5, 5}, Box{470, 100, 80, 80}}) {
        const Status st = model->fit(grey, b, s);
        EXPECT_FALSE(st.ok()) << b.x << "," << b.y << " " << b.w << "x" << b.h;
        EXPECT_EQ(st.error().find('\n'), std::string::npos);
        EXPECT_EQ(st.error().rfind("landmarks: ", 0), 0u) << st.error();
    }
    // More than half inside is fitted (a face at the border of the picture).
    EXPECT_TRUE(model->fit(grey, Box{440, 100, 80, 80}, s).ok());
    EXPECT_FALSE(LandmarkDetector().fit(grey, Box{100, 100, 80, 80}, s).ok());  // no model
    EXPECT_FALSE(model->fit(GrayView(), Box{100, 100, 80, 80}, s).ok());
}

TEST(Landmarks, FitAllocatesNothingAfterWarmUp) {
    auto model = LandmarkDetector::load(kAssets + "/landmarks.bin");
    ASSERT_TRUE(model.ok()) << model.error();
    Shape68 s;
    const Photo& big = photos()[5];    // einstein, 817 x 1024, a 84 px face
    const Photo& small = photos()[0];  // 30 px faces
    ASSERT_TRUE(model->fit(big.grey.view(), big.labels.faces[0].landmarkBox(), s).ok());  // warm-up
    const long before = test::allocations();
    EXPECT_GT(before, 0);
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(model->fit(big.grey.view(), big.labels.faces[0].landmarkBox(), s).ok());
        ASSERT_TRUE(model->fit(small.grey.view(), small.labels.faces[0].landmarkBox(), s).ok());
        // A large box (a shrinking crop) and one at the image border.
        ASSERT_TRUE(model->fit(big.grey.view(), Box{100, 100, 600, 640}, s).ok());
        ASSERT_TRUE(model->fit(small.grey.view(), Box{450, 300, 80, 80}, s).ok());
    }
    EXPECT_EQ(test::allocations() - before, 0);
}

TEST(Landmarks, MirroredImageGivesTheMirroredShape) {
    auto model = LandmarkDetector::load(kAssets + "/landmarks.bin");
    ASSERT_TRUE(model.ok()) << model.error();
    double worst = 0, sum = 0;
    int n = 0;
    for (const Photo& p : photos()) {
        const int W = p.grey.width(), H = p.grey.height();
        GrayImage mirror(W, H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) mirror(x, y) = p.grey(W - 1 - x, y);
        for (const LabelledFace& f : p.labels.faces) {
            const Box b = f.landmarkBox();
            const Box mb{W - b.x - b.w, b.y, b.w, b.h};
            Shape68 a, m;
            ASSERT_TRUE(model->fit(p.grey.view(), b, a).ok());
            ASSERT_TRUE(model->fit(mirror.view(), mb, m).ok());
            // Point i of the mirrored fit is point kIbug68Mirror[i] of the original, reflected.
            Shape68 back;
            for (int i = 0; i < 68; ++i)
                back[kIbug68Mirror[i]] = {static_cast<float>(W - 1) - m[i].x(), m[i].y()};
            const double e = landmarkNme(back, a);
            worst = std::max(worst, e);
            sum += e;
            ++n;
        }
    }
    std::printf("mirror consistency over %d faces: mean %.4f, worst %.4f (of the eye distance)\n",
                n, sum / n, worst);
    // Not exact: the cascade is trained on mirrored copies, not made symmetric, and the
    // crop of a mirrored image is resampled at mirrored, not identical, positions.
    // Measured mean 0.0074, worst 0.0164.
    EXPECT_LT(sum / n, 0.012);
    EXPECT_LT(worst, 0.025);
    for (int i = 0; i < 68; ++i) EXPECT_EQ(kIbug68Mirror[kIbug68Mirror[i]], i);
}

TEST(Landmarks, FeaturePointsAreTheMeansOfTheirIbugPoints) {
    Shape68 s;
    for (int i = 0; i < 68; ++i) s[i] = {static_cast<float>(i), 2.0f * static_cast<float>(i)};
    const auto f = featurePoints(s);
    EXPECT_EQ(f[static_cast<int>(Feature::REyeOuter)], Eigen::Vector2f(36, 72));
    EXPECT_EQ(f[static_cast<int>(Feature::REyeTop)], Eigen::Vector2f(37.5f, 75));
    EXPECT_EQ(f[static_cast<int>(Feature::LEyeBottom)], Eigen::Vector2f(46.5f, 93));
    EXPECT_EQ(f[static_cast<int>(Feature::NoseTip)], Eigen::Vector2f(30, 60));
    // NME: every point 3 px off, eyes 90 px apart -> 1/30.
    Shape68 truth, est;
    for (int i = 0; i < 68; ++i) {
        truth[i] = {static_cast<float>(i), 0};
        est[i] = truth[i] + Eigen::Vector2f(0, 3);
    }
    truth[36] = {0, 0};
    truth[45] = {90, 0};
    est[36] = {0, 3};
    est[45] = {90, 3};
    EXPECT_NEAR(landmarkNme(est, truth), 3.0 / 90.0, 1e-6);
}

TEST(Landmarks, TrainingIsDeterministicAndChecksItsInput) {
    LandmarkTrainParams p;
    p.perturbations = 2;
    p.stages = 2;
    std::vector<LabelledImage> two = {photos()[4].labels, photos()[5].labels};
    auto a = trainLandmarks(two, p), b = trainLandmarks(two, p);
    ASSERT_TRUE(a.ok()) << a.error();
    ASSERT_TRUE(b.ok()) << b.error();
    EXPECT_EQ(a->toBytes(), b->toBytes());
    p.seed = 2;
    auto c = trainLandmarks(two, p);
    ASSERT_TRUE(c.ok());
    EXPECT_NE(a->toBytes(), c->toBytes());
    EXPECT_FALSE(trainLandmarks({photos()[4].labels}, p).ok());  // one face is not enough
    p.modes = 0;
    EXPECT_FALSE(trainLandmarks(two, p).ok());
}

}  // namespace
}  // namespace am::vision
