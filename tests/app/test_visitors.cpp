// A new visitor, as the running appliance counts it: avatar-mirror on the synthetic camera's
// two-visitor scenarios (tests/data/synthetic/visitor_*.toml), consumer-paced, so that every
// figure is in the clip's time (the track CSV's t_us) and not the machine's speed. Which
// head is tracked is told by the tracked nose tip's side of the picture; the visitor count
// by the status file written at exit, the takeover by its log line.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/json.h"
#include "core/features.h"
#include "process.h"
#include "test_data.h"

namespace am {
namespace {

struct Row {
    double tS = 0;  // clip time from the first frame
    std::string state;
    double noseX = -1;  // the nose tip's x in pixels, -1 when not tracked
};

// A --track-csv (or --truth-csv) file: t_us from the first row, state, nose tip x.
std::vector<Row> readRows(const std::string& path) {
    std::vector<Row> rows;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // header
    const size_t noseColumn = 9 + 2 * static_cast<size_t>(Feature::NoseTip);
    double t0 = -1;
    while (std::getline(in, line)) {
        std::vector<std::string> c;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
        if (c.size() < 3) break;
        const double tUs = std::stod(c[1]);
        if (t0 < 0) t0 = tUs;
        Row r;
        r.tS = (tUs - t0) * 1e-6;
        r.state = c[2];
        if (c.size() > noseColumn && !c[noseColumn].empty()) r.noseX = std::stod(c[noseColumn]);
        rows.push_back(r);
    }
    return rows;
}

int countLines(const std::string& text, const std::string& needle) {
    int n = 0;
    for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1))
        ++n;
    return n;
}

double visitorsTotal(const std::string& statusPath) {
    auto j = app::parseJson(test::readFile(statusPath));
    if (!j) return -1;
    const app::JsonValue* v = j->find("visitors_total");
    return v && v->isNumber() ? v->number : -1;
}

struct MirrorRun {
    test::ProcessResult process;
    std::vector<Row> track, truth;
    double visitors = -1;
};

MirrorRun runScenario(const std::string& name) {
    const std::string dir = test::scratchDir("visitors_" + name);
    const std::string config = dir + "/mirror.toml";
    std::ofstream(config) << "[display]\nuri = \"none\"\n[button]\nuri = \"none\"\n[log]\n"
                             "stats_every_s = 0\nstatus = \""
                          << dir << "/status.json\"\n";
    MirrorRun run;
    run.process =
        test::runProcess({AM_MIRROR_EXE, "--config", config, "--camera",
                          "synthetic:" + test::dataPath("synthetic/" + name + ".toml"),
                          "--track-csv", dir + "/track.csv", "--truth-csv", dir + "/truth.csv"},
                         120);
    run.track = readRows(dir + "/track.csv");
    run.truth = readRows(dir + "/truth.csv");
    run.visitors = visitorsTotal(dir + "/status.json");
    return run;
}

// visitor_swap: the first face slides out to the right (gone by ~1.8 s), a second one slides
// in from the left from 5 s, in the middle at 6.5 s. The mirror loses the first (LOST, then
// SEARCH while nobody is there), tracks the second for good within a second of its whole
// face being in the picture, and counts two visitors (the gap is over the app's 3 s).
TEST(MirrorProcessVisitors, AFaceThatLeavesAndAnotherThatComesAreTwoVisitors) {
    const MirrorRun run = runScenario("visitor_swap");
    ASSERT_EQ(run.process.exitCode, 0) << run.process.err;
    ASSERT_EQ(run.track.size(), 150u);
    ASSERT_EQ(run.truth.size(), 150u);
    int firstTracked = 0, trackedWhileAway = 0, lost = 0;
    double inView = -1;                // the second face whole in the picture (the truth)
    size_t steady = run.track.size();  // tracked from here to the end
    while (steady > 0 && run.track[steady - 1].state == "TRACK") --steady;
    for (size_t i = 0; i < run.track.size(); ++i) {
        const Row& r = run.track[i];
        const bool tracking = r.state == "TRACK";
        if (r.tS < 1.0) firstTracked += tracking;
        if (r.tS >= 2.5 && r.tS < 5.0) trackedWhileAway += tracking;
        if (r.tS >= 1.0 && r.tS < 5.0) lost += r.state == "LOST";
        if (r.tS >= 5.0 && inView < 0 && run.truth[i].state == "TRACK") inView = r.tS;
    }
    const double tracked = steady < run.track.size() ? run.track[steady].tS : -1;
    std::printf(
        "first face tracked in %d of its 15 frames before 1 s; LOST rows while it left %d; "
        "the second face whole in the picture at %.2f s, tracked from %.2f s to the end (%.2f "
        "s later); visitors %.0f\n",
        firstTracked, lost, inView, tracked, tracked - inView, run.visitors);
    EXPECT_GE(firstTracked, 10);
    EXPECT_GE(lost, 1) << "the first face was lost";
    EXPECT_EQ(trackedWhileAway, 0) << "nobody is in the picture then";
    ASSERT_GT(inView, 5.0);
    ASSERT_LT(steady, run.track.size()) << "the second face is not tracked at the end";
    EXPECT_LE(tracked - inView, 1.0);
    EXPECT_EQ(run.visitors, 2);
    EXPECT_EQ(countLines(run.process.err, "took over"), 0) << run.process.err;
}

// visitor_nearer: the first face stands back on the left; at 2 s a nearer one (1.6 times
// as wide) steps in on the right and stays. The mirror keeps the first for the second it
// must stay, then takes the newcomer over within about a second more (the check runs every
// 250 ms), once, logs it and counts two visitors.
TEST(MirrorProcessVisitors, ANearerVisitorWhoStaysTakesOver) {
    const MirrorRun run = runScenario("visitor_nearer");
    ASSERT_EQ(run.process.exitCode, 0) << run.process.err;
    ASSERT_EQ(run.track.size(), 120u);
    constexpr double kArrives = 2.0;
    constexpr double kCentreX =
        160;  // the picture's middle: left the first face, right the newcomer
    int leftBefore = 0, framesBefore = 0, rightAfter = 0, framesAfter = 0;
    double takeover = -1;
    for (const Row& r : run.track) {
        const bool tracking = r.state == "TRACK";
        if (r.tS >= 1.0 && r.tS < kArrives + 1.0)
            ++framesBefore, leftBefore += tracking && r.noseX >= 0 && r.noseX < kCentreX;
        if (r.tS >= kArrives && takeover < 0 && tracking && r.noseX >= kCentreX) takeover = r.tS;
        if (takeover >= 0 && r.tS >= takeover + 0.5)
            ++framesAfter, rightAfter += tracking && r.noseX >= kCentreX;
    }
    std::printf(
        "the first face tracked in %d of %d frames at 1..3 s; the newcomer (at %.1f s) tracked "
        "from %.2f s (%.2f s after it came), then in %d of %d frames; visitors %.0f\n",
        leftBefore, framesBefore, kArrives, takeover, takeover - kArrives, rightAfter, framesAfter,
        run.visitors);
    EXPECT_EQ(leftBefore, framesBefore) << "the first visitor lost the mirror early";
    ASSERT_GT(takeover, 0) << "never taken over";
    EXPECT_GE(takeover - kArrives, 1.0) << "before the newcomer had stayed a second";
    EXPECT_LE(takeover - kArrives, 2.0) << "more than a second after it had stayed one";
    EXPECT_GE(rightAfter, framesAfter * 9 / 10);
    EXPECT_EQ(countLines(run.process.err, "tracker: a nearer visitor took over"), 1)
        << run.process.err;
    EXPECT_EQ(run.visitors, 2);
}

}  // namespace
}  // namespace am
