// avatar-tool landmarks, run as a user runs it: the 17 feature points of the detected face on
// a real photo against the labels, a grey photo without a detectable face, a bad file.
//
// The shipped assets/landmarks.bin was trained on these photos' faces (all 20), so the
// bound is a regression check of the tool and asset together, not a held-out accuracy
// (that is tests/vision/test_landmarks.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "core/features.h"
#include "process.h"
#include "test_data.h"
#include "vision/skin_labels.h"

namespace am::test {
namespace {

const std::string kAssetDir = std::string(AM_SOURCE_DIR) + "/assets";

struct Point {
    std::string file, name;
    double x = 0, y = 0;
};

std::vector<Point> parse(const std::string& out) {
    std::vector<Point> pts;
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) {
        Point p;
        const size_t a = line.find(','), b = line.find(',', a + 1), c = line.find(',', b + 1);
        if (a == std::string::npos || b == std::string::npos || c == std::string::npos) continue;
        p.file = line.substr(0, a);
        p.name = line.substr(a + 1, b - a - 1);
        p.x = std::stod(line.substr(b + 1, c - b - 1));
        p.y = std::stod(line.substr(c + 1));
        pts.push_back(p);
    }
    return pts;
}

TEST(ToolLandmarks, FeaturePointsOfTheDetectedFaceAreNearTheLabels) {
    const std::string image = dataPath("faces/2008_001009.jpg");
    const ProcessResult r = runProcess({AM_TOOL_EXE, "landmarks", "--assets", kAssetDir, image});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::vector<Point> pts = parse(r.out);
    ASSERT_EQ(pts.size(), static_cast<size_t>(kFeatureCount)) << r.out;
    for (int k = 0; k < kFeatureCount; ++k) {
        EXPECT_EQ(pts[k].file, image);
        EXPECT_EQ(pts[k].name, kFeatureNames[k]);
    }
    // The labelled face the points belong to: the one whose right outer eye corner is nearest.
    auto labels = vision::loadDlibXml(dataPath("faces/training_with_face_landmarks.xml"));
    ASSERT_TRUE(labels.ok()) << labels.error();
    const vision::LabelledFace* face = nullptr;
    double nearest = 1e9;
    for (const auto& li : *labels)
        if (li.path.find("2008_001009") != std::string::npos)
            for (const auto& f : li.faces) {
                const double d = std::hypot(f.points[36][0] - pts[0].x, f.points[36][1] - pts[0].y);
                if (d < nearest) {
                    nearest = d;
                    face = &f;
                }
            }
    ASSERT_NE(face, nullptr);
    double sum = 0, worst = 0;
    for (int k = 0; k < kFeatureCount; ++k) {
        const Ibug68Source s = kFeatureFromIbug68[k];
        const double tx = 0.5 * (face->points[s.a][0] + face->points[s.b][0]);
        const double ty = 0.5 * (face->points[s.a][1] + face->points[s.b][1]);
        const double e = std::hypot(pts[k].x - tx, pts[k].y - ty);
        sum += e;
        worst = std::max(worst, e);
    }
    const double iod = std::hypot(face->points[36][0] - face->points[45][0],
                                  face->points[36][1] - face->points[45][1]);
    std::printf(
        "2008_001009: 17 feature points, mean error %.2f px, worst %.2f px (eye distance %.1f "
        "px)\n",
        sum / kFeatureCount, worst, iod);
    // Measured mean 0.32 px, worst 0.76 px on this 71 px wide face (eye distance 41 px), a
    // face the asset was trained on; held out, faces this size are about 0.05 x 41 = 2 px off.
    EXPECT_LT(sum / kFeatureCount, 1.0);
    EXPECT_LT(worst, 2.0);
}

TEST(ToolLandmarks, NoFaceAndBadFilesAreOneLineAndTheExitCodeSaysSo) {
    // einstein.jpg is grey: the skin detector finds no face in it.
    const std::string grey = dataPath("faces/einstein.jpg");
    ProcessResult r = runProcess({AM_TOOL_EXE, "landmarks", "--assets", kAssetDir, grey});
    EXPECT_EQ(r.exitCode, 3);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err, "avatar-tool landmarks: " + grey + ": no face found\n");

    const std::string dir = scratchDir("tool-landmarks");
    const std::string bad = dir + "/not_an_image.jpg";
    std::FILE* f = std::fopen(bad.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fputs("this is not a JPEG", f);
    std::fclose(f);
    r = runProcess(
        {AM_TOOL_EXE, "landmarks", "--assets", kAssetDir, bad, dataPath("faces/2008_001009.jpg")});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(parse(r.out).size(),
              static_cast<size_t>(kFeatureCount));  // the good file still printed
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;

    r = runProcess({AM_TOOL_EXE, "landmarks", "--model", dir + "/missing.bin", grey});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("missing.bin: cannot open"), std::string::npos) << r.err;

    r = runProcess({AM_TOOL_EXE, "landmarks"});
    EXPECT_EQ(r.exitCode, 2);

    // A folder given as an image says so, not "unknown image type".
    r = runProcess({AM_TOOL_EXE, "landmarks", "--assets", kAssetDir, dir});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(r.err, "avatar-tool landmarks: " + dir + ": not a regular file (a directory)\n");
}

// --box is exactly four integers in range: no value wraps at 32 bits, none is dropped.
TEST(ToolLandmarks, ABoxIsFourIntegersInRange) {
    const std::string image = dataPath("faces/2008_001009.jpg");
    for (const char* bad : {"99999999999,1,50,50", "1,2,3,4,5", "1,2,3", "1,2,3,", "-1,0,50,50",
                            "0,0,0,50", "0,0,50,9000", "a,b,c,d", "1,2,3,4 "}) {
        const ProcessResult r =
            runProcess({AM_TOOL_EXE, "landmarks", "--assets", kAssetDir, "--box", bad, image});
        EXPECT_EQ(r.exitCode, 2) << bad;
        EXPECT_EQ(r.err, std::string("avatar-tool landmarks: --box '") + bad +
                             "': expected x,y,w,h (four integers, x and y from 0, w and h from "
                             "1, each at most 8192)\n");
    }
    const ProcessResult r = runProcess(
        {AM_TOOL_EXE, "landmarks", "--assets", kAssetDir, "--box", "10,10,60,60", image});
    EXPECT_EQ(r.exitCode, 0) << r.err;
}

// $AM_ASSET_DIR names the assets' folder: a wrong one is the error, not a reason to take
// ./assets instead.
TEST(ToolLandmarks, AWrongAssetDirIsNamedNotPassedOver) {
    const ProcessResult r = runProcess({AM_TOOL_EXE, "landmarks", dataPath("faces/einstein.jpg")},
                                       60, {"AM_ASSET_DIR=/nonexistent"});
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("/nonexistent/landmarks.bin"), std::string::npos) << r.err;
}

// What detect and landmarks print must arrive: stdout on a full device is a failure.
TEST(ToolLandmarks, AFullStdoutIsAFailure) {
    const std::string image = dataPath("faces/2008_001009.jpg");
    for (const char* command : {"detect", "landmarks"}) {
        const ProcessResult r =
            runProcess({"/bin/sh", "-c",
                        std::string("exec '") + AM_TOOL_EXE + "' " + command + " --assets '" +
                            kAssetDir + "' '" + image + "' >/dev/full"});
        EXPECT_EQ(r.exitCode, 1) << command;
        EXPECT_EQ(r.err, std::string("avatar-tool ") + command +
                             ": stdout: write failed: No space left on device\n");
    }
}

}  // namespace
}  // namespace am::test
