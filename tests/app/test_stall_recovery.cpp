// A camera that stalls for 3 s while the visitor goes on moving: once frames come back the
// mirror follows the visitor again within a second (issue 18's target), measured in the
// frames' own times (the track CSV's t_us). The synthetic camera plays step_aside
// consumer-paced with stall_drops=1, so the stall loses its 45 frames as a live camera
// would: the frame after it shows the head 3 s further on (turned 40 deg the other way,
// 140 mm to the side, 100 mm nearer) and carries a time 3 s later, whatever the speed of
// this machine. The stall outlasts timeout_ms (2000 by default): the camera is restarted,
// as a real one would be. Followed = TRACK with the yaw within 8 deg of the truth's (the
// tracker's own error on this scenario reaches 6 deg without a stall, while it turns and
// steps aside).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "process.h"
#include "test_data.h"

namespace am {
namespace {

struct Row {
    double tS = 0;
    std::string state;
    double yawDeg = NAN;
};

std::vector<Row> readRows(const std::string& path) {
    std::vector<Row> rows;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
        std::stringstream ss(line);
        std::string frame, tUs, state, yaw;
        if (!std::getline(ss, frame, ',') || !std::getline(ss, tUs, ',') ||
            !std::getline(ss, state, ','))
            break;
        Row r{std::stod(tUs) * 1e-6, state};
        if (std::getline(ss, yaw, ',') && !yaw.empty()) r.yawDeg = std::stod(yaw);
        rows.push_back(r);
    }
    return rows;
}

TEST(MirrorProcessStall, FollowsTheVisitorAgainWithinASecondOfFramesReturning) {
    const std::string dir = test::scratchDir("mirror_stall");
    constexpr size_t kStallAt = 30;  // 2.0 s into the clip
    constexpr double kMaxYawErrorDeg = 8;
    const auto r = test::runProcess(
        {AM_MIRROR_EXE, "--camera",
         "synthetic:" + test::dataPath("synthetic/step_aside.toml") +
             "?stall_at=" + std::to_string(kStallAt) + "&stall_ms=3000&stall_drops=1",
         "--display", "none", "--button", "none", "--track-csv", dir + "/track.csv", "--truth-csv",
         dir + "/truth.csv"},
        120);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("no frame for"), std::string::npos) << "the stall was not noticed";
    EXPECT_NE(r.err.find("stalls 1,"), std::string::npos) << r.err;
    const std::vector<Row> track = readRows(dir + "/track.csv");
    const std::vector<Row> truth = readRows(dir + "/truth.csv");
    ASSERT_EQ(track.size(), 120u - 45u) << "the stall's 45 frames are lost, the others kept";
    ASSERT_EQ(truth.size(), track.size());
    auto followed = [&](size_t i) {
        return track[i].state == "TRACK" &&
               std::abs(track[i].yawDeg - truth[i].yawDeg) <= kMaxYawErrorDeg;
    };
    const Row& before = track[kStallAt - 1];
    const Row& back = track[kStallAt];
    size_t again = kStallAt;
    while (again < track.size() && !followed(again)) ++again;
    ASSERT_LT(again, track.size()) << "never followed again";
    int lostAfter = 0;
    for (size_t i = again; i < track.size(); ++i) lostAfter += !followed(i);
    const double recoveryS = track[again].tS - back.tS;
    std::printf(
        "before the stall: %s, yaw %.1f (truth %.1f); frames back %.3f s later, the first one "
        "%s; followed again %.3f s (%zu frames) after frames returned, then lost in %d of %zu "
        "frames\n",
        before.state.c_str(), before.yawDeg, truth[kStallAt - 1].yawDeg, back.tS - before.tS,
        back.state.c_str(), recoveryS, again - kStallAt, lostAfter, track.size() - again);
    EXPECT_TRUE(followed(kStallAt - 1)) << "nothing to recover";
    EXPECT_NEAR(back.tS - before.tS, 3.0 + 1 / 15.0, 1e-3) << "the stall's gap in frame time";
    EXPECT_LE(recoveryS, 1.0);
    EXPECT_EQ(lostAfter, 0);
}

}  // namespace
}  // namespace am
