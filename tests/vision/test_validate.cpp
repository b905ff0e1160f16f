// Every parameter set of vision fails the same way on a bad value: naming the set, the field,
// the value and the field's range (vision/src/param_table.h); the defaults pass.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "feature_tracker.h"
#include "head_pose.h"
#include "landmark_pose.h"
#include "lk.h"
#include "pyramid.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"
#include "vision/tracker.h"

namespace am::vision {
namespace {

TEST(Validate, DefaultsPass) {
    EXPECT_TRUE(validate(LkParams{}).ok());
    EXPECT_TRUE(validate(PyramidParams{}).ok());
    EXPECT_TRUE(validate(HeadPoseParams{}).ok());
    EXPECT_TRUE(validate(DetectorParams{}).ok());
    EXPECT_TRUE(validate(OneEuroParams{}).ok());
    EXPECT_TRUE(validate(FeatureTrackerParams{}).ok());
    EXPECT_TRUE(validate(LandmarkPoseParams{}).ok());
    EXPECT_TRUE(validate(LandmarkTrainParams{}).ok());
    EXPECT_TRUE(validate(TrackerParams{}).ok());
}

TEST(Validate, LkNamesFieldAndRange) {
    EXPECT_EQ(validate(LkParams{.windowSize = 3}).error(), "lk: windowSize 3 outside 5..63");
    EXPECT_EQ(validate(LkParams{.fbThreshold = 9.f}).error(), "lk: fbThreshold 9 outside 0.05..5");
    LkTracker lk;
    EXPECT_EQ(lk.setParams({.maxLevel = 8}).error(), "lk: maxLevel 8 outside 0..7");
}

TEST(Validate, PyramidNamesFieldAndRange) {
    EXPECT_EQ(validate(PyramidParams{.maxLevel = 9}).error(), "pyramid: maxLevel 9 outside 0..7");
}

TEST(Validate, HeadPoseNamesFieldAndRange) {
    HeadPoseParams p;
    p.levels = 7;
    EXPECT_EQ(validate(p).error(), "head pose: levels 7 outside 1..5");
    p = {};
    p.depthRatio = 3;
    EXPECT_EQ(validate(p).error(), "head pose: depthRatio 3 outside 1..2.5");
    p = {};
    p.faceWidthShare = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(validate(p).error(), "head pose: faceWidthShare nan outside 0.5..2");
}

// The head tracker no longer clamps: parameters out of range make init() fail, naming them.
TEST(Validate, HeadTrackerRefusesInsteadOfClamping) {
    HeadPoseParams p;
    p.levels = 9;
    HeadPoseTracker head(p);
    EXPECT_EQ(head.params().levels, 9);
    GrayImage img(64, 64);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) img.row(y)[x] = static_cast<uint8_t>((x * 7 + y * 3) & 255);
    Pyramid pyr;
    ASSERT_TRUE(pyr.build(img.view(), {.maxLevel = 2, .gradients = true}).ok());
    const Status st = head.init(pyr, Box{16, 16, 32, 32});
    EXPECT_EQ(st.error(), "head pose: levels 9 outside 1..5");
    EXPECT_FALSE(head.initialised());
}

TEST(Validate, DetectorNamesFieldAndRange) {
    DetectorParams p;
    p.maxBlobs = 0;
    EXPECT_EQ(validate(p).error(), "face detector: maxBlobs 0 outside 1..64");
    p = {};
    ASSERT_TRUE(setDetectorParam(p, "scaleStep", "1.6").ok());  // set by the same table
    EXPECT_EQ(validate(p).error(), "face detector: scaleStep 1.6 outside 1.05..1.5");
}

TEST(Validate, FeaturesNameFieldAndRange) {
    FeatureTrackerParams p;
    p.windowShare = 2;
    EXPECT_EQ(validate(p).error(), "features: windowShare 2 outside 0.05..1");
    p = {};
    p.lk.windowSize = 99;
    EXPECT_EQ(validate(p).error(), "features: lk: windowSize 99 outside 5..63");
    p = {};
    p.smoothing.beta = -1;
    EXPECT_EQ(validate(p).error(), "features: one euro filter: beta -1 outside 0..10");
}

TEST(Validate, LandmarkPoseNamesFieldAndRange) {
    EXPECT_EQ(validate(LandmarkPoseParams{.iterations = 0}).error(),
              "landmark pose: iterations 0 outside 1..50");
    Shape68 shape{};
    LandmarkPose out;
    EXPECT_EQ(poseFromLandmarks(shape, 500, 320, 240, out, {.huberPx = 1}).error(),
              "landmark pose: huberPx 1 outside 0.005..0.5");
}

TEST(Validate, LandmarkTrainingNamesFieldAndRange) {
    LandmarkTrainParams p;
    p.stages = 0;
    EXPECT_EQ(validate(p).error(), "train-landmarks: stages 0 outside 1..10");
    p = {};
    p.weightBits = 12;
    EXPECT_EQ(validate(p).error(), "train-landmarks: weightBits 12 is neither 8 nor 16");
    p = {};
    p.modes = 0;
    EXPECT_EQ(trainLandmarks({}, p).error(), "train-landmarks: modes 0 outside 1..136");
}

TEST(Validate, TrackerNamesFieldAndRangeOfEverySet) {
    TrackerParams p;
    p.detectEvery = 0;
    EXPECT_EQ(validate(p).error(), "tracker: detectEvery 0 outside 1..30");
    p = {};
    p.headPose.levels = 0;
    EXPECT_EQ(validate(p).error(), "tracker: head pose: levels 0 outside 1..5");
    p = {};
    p.detector.nmsIou = 2;
    EXPECT_EQ(validate(p).error(), "tracker: face detector: nmsIou 2 outside 0..1");
    p = {};
    p.features.maxDvScale = 0;
    EXPECT_EQ(validate(p).error(), "tracker: features: maxDvScale 0 outside 0.2..5");
    // The head tracker's focal length is the tracker's.
    p = {};
    p.focalPx = 20;
    EXPECT_EQ(validate(p).error(), "tracker: focalPx 20 outside 50..10000");
    EXPECT_EQ(Tracker::create("/nonexistent", p).error(), "tracker: focalPx 20 outside 50..10000");
}

}  // namespace
}  // namespace am::vision
