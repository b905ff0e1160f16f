// The configuration loader: defaults, values, and one clear line for each kind of mistake.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "app/config.h"
#include "test_data.h"

namespace am::app {
namespace {

Status parse(const std::string& text, Config& c) {
    return parseConfig(text, "test.toml", c);
}

TEST(Config, ValuesOverrideDefaultsAndTheRestStays) {
    Config c;
    ASSERT_TRUE(
        parse("[camera]\nuri = \"v4l2:/dev/video2\"\nwidth = 1280\n[display]\ninset = false\n"
              "inset_scale = 0.5\n[log]\nlevel = \"debug\"\n",
              c)
            .ok());
    EXPECT_EQ(c.camera.uri, "v4l2:/dev/video2");
    EXPECT_EQ(c.camera.device.width, 1280);
    EXPECT_EQ(c.camera.device.height, 480);  // untouched default
    EXPECT_FALSE(c.display.inset);
    EXPECT_DOUBLE_EQ(c.display.insetScale, 0.5);
    EXPECT_EQ(c.log.level, "debug");
}

TEST(Config, EachMistakeIsOneLineNamingTheKey) {
    struct Case {
        const char* text;
        const char* expect;
    };
    const Case cases[] = {
        {"[camera]\nwidht = 640\n", "test.toml:2: unknown key 'camera.widht'"},
        {"[camrea]\nwidth = 640\n", "unknown table or key 'camrea'"},
        {"camera = 3\n", "'camera' must be a table"},
        {"[camera]\nwidth = \"640\"\n", "camera.width: expected an integer"},
        {"[camera]\nwidth = 99999\n", "camera.width = 99999 is out of range [64, 4096]"},
        {"[camera]\nfps = 0\n", "camera.fps = 0 is out of range [1, 120]"},
        {"[display]\ninset = 1\n", "display.inset: expected a boolean"},
        {"[display]\ninset_scale = 7.5\n", "display.inset_scale = 7.5 is out of range [0.1, 1]"},
        {"[display]\ninset_scale = nan\n", "display.inset_scale = nan is out of range"},
        {"[log]\nlevel = \"chatty\"\n", "log.level = \"chatty\" is not one of"},
        {"[camera]\nuri = 5\n", "camera.uri: expected a string"},
        {"[camera\nuri = \"x\"\n", "test.toml:1:"},
        {"[camera]\nwidth = 640\nwidth = 320\n", "test.toml:3:"},
    };
    for (const Case& k : cases) {
        Config c;
        const Status s = parse(k.text, c);
        ASSERT_FALSE(s.ok()) << "accepted: " << k.text;
        EXPECT_NE(s.error().find(k.expect), std::string::npos) << s.error();
        EXPECT_EQ(s.error().find('\n'), std::string::npos) << "one line: " << s.error();
        EXPECT_EQ(s.error().rfind("config ", 0), 0u) << s.error();
    }
}

TEST(Config, MissingFileSaysSo) {
    Config c;
    const Status s = loadConfigFile("/nonexistent/avatar.toml", c);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error(), "config /nonexistent/avatar.toml: cannot open: No such file or directory");
}

TEST(Config, PrintedConfigReadsBackToTheSameValues) {
    Config a;
    ASSERT_TRUE(parse("[camera]\nuri = \"file:x.y4m?pace=consumer\"\nbuffers = 8\n[display]\n"
                      "inset_scale = 0.3\n[button]\nuri = \"script:5,L9\"\n",
                      a)
                    .ok());
    const std::string printed = printConfig(a);
    Config b;
    ASSERT_TRUE(parse(printed, b).ok()) << printed;
    EXPECT_EQ(printConfig(b), printed);
    EXPECT_EQ(b.camera.uri, "file:x.y4m?pace=consumer");
    EXPECT_EQ(b.camera.device.bufferCount, 8);
    EXPECT_DOUBLE_EQ(b.display.insetScale, 0.3);
    EXPECT_EQ(b.button.uri, "script:5,L9");
}

// Every key is documented in config/README.md with its default, and the shipped files load.
TEST(Config, EveryKeyIsDocumentedWithItsDefault) {
    std::ifstream in(std::string(AM_SOURCE_DIR) + "/config/README.md");
    ASSERT_TRUE(in) << "config/README.md is missing";
    std::stringstream doc;
    doc << in.rdbuf();
    Config defaults;
    std::istringstream printed(printConfig(defaults));
    std::string table, line;
    while (std::getline(printed, line)) {
        if (line.empty()) continue;
        if (line.front() == '[') {
            table = line.substr(1, line.size() - 2);
            continue;
        }
        const std::string key = line.substr(0, line.find(" = "));
        const std::string value = line.substr(line.find(" = ") + 3);
        const std::string row = "| `" + table + "." + key + "` | `" + value + "` |";
        EXPECT_NE(doc.str().find(row), std::string::npos) << "not documented as: " << row;
    }
}

TEST(Config, ShippedConfigurationsLoad) {
    for (const char* name : {"avatar-mirror.toml", "host.toml"}) {
        Config c;
        const Status s = loadConfigFile(std::string(AM_SOURCE_DIR) + "/config/" + name, c);
        EXPECT_TRUE(s.ok()) << s.error();
    }
}

}  // namespace
}  // namespace am::app

namespace am::app {
namespace {

// Found by fuzz_config: toml++ quotes the bad text, newline included.
TEST(Config, ParserMessagesStayOnOneLine) {
    Config c;
    const Status s = parseConfig("[display]\ninset = tru\n\n", "test.toml", c);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().find('\n'), std::string::npos) << s.error();
    EXPECT_NE(s.error().find("test.toml:2:"), std::string::npos) << s.error();
}

}  // namespace
}  // namespace am::app
