// The synthetic camera's scenario file: one-line errors naming file:line and the key, and
// the interpolation between keys. No GL.
#include <gtest/gtest.h>

#include <cmath>

#include "synthetic/scenario.h"
#include "test_data.h"

namespace am::hal {
namespace {

const char* kHeader =
    "texture = \"a.jpg\"\nlandmarks = \"a.pts\"\nwidth = 320\nheight = 240\nfps = 10\nfocal_px = "
    "300\n";

std::string withKeys(const std::string& keys) {
    return std::string(kHeader) + keys;
}

TEST(SyntheticScenario, ParsesAndResolvesPaths) {
    auto sc = parseScenario(withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 2.5\nyaw_deg = 30\n"),
                            "/some/dir/s.toml");
    ASSERT_TRUE(sc.ok()) << sc.error();
    EXPECT_EQ(sc->texture, "/some/dir/a.jpg");
    EXPECT_EQ(sc->landmarks, "/some/dir/a.pts");
    EXPECT_EQ(sc->width, 320);
    EXPECT_DOUBLE_EQ(sc->durationS(), 2.5);
    EXPECT_EQ(sc->frameCount(), 25);  // frames at 0, 0.1, ... 2.4 s: the clip ends at the last key
}

TEST(SyntheticScenario, InterpolatesLinearlyAndInherits) {
    auto sc = parseScenario(withKeys("[[key]]\nt_s = 0\ntz_mm = 500\nlight = 1\n"
                                     "[[key]]\nt_s = 2\nyaw_deg = 40\nmouth_open = 1\nlight = 0.5\n"
                                     "[[key]]\nt_s = 3\npitch_deg = -10\n"),
                            "s.toml");
    ASSERT_TRUE(sc.ok()) << sc.error();
    const ScenarioState a = sc->at(0.5);
    EXPECT_NEAR(a.yawDeg, 10, 1e-9);
    EXPECT_NEAR(a.mouthOpen, 0.25, 1e-9);
    EXPECT_NEAR(a.light, 0.875, 1e-9);
    EXPECT_NEAR(a.tzMm, 500, 1e-9);  // inherited by later keys
    const ScenarioState b = sc->at(2.5);
    EXPECT_NEAR(b.yawDeg, 40, 1e-9);  // the third key keeps yaw 40 and mouth_open 1
    EXPECT_NEAR(b.mouthOpen, 1, 1e-9);
    EXPECT_NEAR(b.pitchDeg, -5, 1e-9);
    EXPECT_NEAR(sc->at(99).pitchDeg, -10, 1e-9);
}

// A [[visitor]]: its own photo (resolved like the first head's) and keys in the clip's time,
// present from its first key to its last; the clip's length stays the first head's.
TEST(SyntheticScenario, VisitorsHaveTheirOwnPhotoKeysAndSpan) {
    auto sc = parseScenario(withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 4\n"
                                     "[[visitor]]\ntexture = \"b.jpg\"\nlandmarks = \"b.pts\"\n"
                                     "[[visitor.key]]\nt_s = 1\ntz_mm = 400\n"
                                     "[[visitor.key]]\nt_s = 3\nyaw_deg = 20\n"),
                            "/d/s.toml");
    ASSERT_TRUE(sc.ok()) << sc.error();
    EXPECT_DOUBLE_EQ(sc->durationS(), 4);
    ASSERT_EQ(sc->visitors.size(), 1u);
    const ScenarioVisitor& v = sc->visitors[0];
    EXPECT_EQ(v.texture, "/d/b.jpg");
    EXPECT_EQ(v.landmarks, "/d/b.pts");
    EXPECT_FALSE(v.presentAt(0.9));
    EXPECT_TRUE(v.presentAt(1.0));
    EXPECT_TRUE(v.presentAt(3.0));
    EXPECT_FALSE(v.presentAt(3.1));
    EXPECT_NEAR(v.at(2).yawDeg, 10, 1e-9);
    EXPECT_NEAR(v.at(2).tzMm, 400, 1e-9);    // inherited, as in [[key]]
    EXPECT_NEAR(sc->at(2).tzMm, 600, 1e-9);  // the first head is not the visitor
}

TEST(SyntheticScenario, ErrorsAreOneLineWithFileLineAndKey) {
    struct Case {
        std::string text;
        std::string expect;  // a part of the message
    };
    const std::vector<Case> cases = {
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\nyawdeg = 3\n"),
         "s.toml:11: key 'yawdeg': unknown"},
        {withKeys("colour = 3\n[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n"),
         "s.toml:7: key 'colour': unknown"},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\nyaw_deg = \"left\"\n"),
         "s.toml:11: key 'yaw_deg': expected a number"},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\nmouth_open = 1.5\n"),
         "s.toml:11: key 'mouth_open' = 1.5 is out of range [0, 1]"},
        {withKeys("[[key]]\nt_s = 1\n[[key]]\nt_s = 1\n"),
         "s.toml:9: key 't_s' = 1: keys must be in increasing time"},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nyaw_deg = 1\n"), "s.toml:9: key 't_s': missing"},
        {std::string(kHeader).replace(0, 18, "") + "[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n",
         "s.toml: key 'texture': missing"},
        {"texture = 3\n", "s.toml:1: key 'texture': expected a string"},
        {withKeys("[[key]]\nt_s = 0\n").replace(0, 0, ""), "at least two [[key]]"},
        {std::string(kHeader).replace(std::string(kHeader).find("320"), 3, "321") +
             "[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n",
         "s.toml:3: key 'width' = 321 must be even"},
        {"width = = 3\n", "s.toml:1: "},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n[[visitor]]\nlandmarks = \"b.pts\"\n"
                  "[[visitor.key]]\nt_s = 0\n[[visitor.key]]\nt_s = 1\n"),
         "s.toml:11: key 'texture': missing in [[visitor]]"},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n[[visitor]]\ntexture = \"b.jpg\"\n"
                  "landmarks = \"b.pts\"\n[[visitor.key]]\nt_s = 0\n"),
         "at least two [[visitor.key]]"},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n[[visitor]]\ntexture = \"b.jpg\"\n"
                  "landmarks = \"b.pts\"\nsize = 2\n"),
         "s.toml:14: key 'size': unknown in [[visitor]]"},
        {withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n[[visitor]]\ntexture = \"b.jpg\"\n"
                  "landmarks = \"b.pts\"\n[[visitor.key]]\nt_s = 0\n[[visitor.key]]\nt_s = 1\n"
                  "yawdeg = 3\n"),
         "s.toml:18: key 'yawdeg': unknown in [[visitor.key]]"},
    };
    for (const Case& c : cases) {
        auto sc = parseScenario(c.text, "s.toml");
        ASSERT_FALSE(sc.ok()) << c.expect;
        EXPECT_NE(sc.error().find(c.expect), std::string::npos) << sc.error();
        EXPECT_EQ(sc.error().find('\n'), std::string::npos) << sc.error();
    }
}

TEST(SyntheticScenario, MissingTextureNamesTheFile) {
    const std::string dir = test::scratchDir("synthetic_missing_texture");
    const std::string path = dir + "/s.toml";
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(withKeys("[[key]]\nt_s = 0\n[[key]]\nt_s = 1\n").c_str(), f);
    std::fclose(f);
    auto sc = loadScenario(path);
    ASSERT_FALSE(sc.ok());
    EXPECT_NE(sc.error().find("key 'texture': no such file"), std::string::npos) << sc.error();
    EXPECT_NE(sc.error().find(path + ":1: "), std::string::npos) << sc.error();
}

TEST(SyntheticScenario, RepositoryScenariosParse) {
    for (const char* name :
         {"slow_turns", "fast_turns", "nods", "lighting", "leave_reenter", "expressions",
          "turns_60s", "visitor_swap", "visitor_nearer", "step_aside"}) {
        auto sc = loadScenario(test::dataPath(std::string("synthetic/") + name + ".toml"));
        ASSERT_TRUE(sc.ok()) << sc.error();
        if (std::string(name) == "turns_60s") {
            EXPECT_DOUBLE_EQ(sc->durationS(), 60);
        } else {
            EXPECT_LE(sc->durationS(), 10) << name;
        }
    }
}

}  // namespace
}  // namespace am::hal
