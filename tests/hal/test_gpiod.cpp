// The libgpiod button on this machine, which has no GPIO chip: start() fails with one line
// naming the chip, and URIs are checked. (Edge handling is the debouncer's, tested in
// test_debounce.cpp; a gpio-sim run belongs to the qemu harness.)
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "hal/button.h"
#include "recorded/mirror_process.h"

namespace am::hal {
namespace {

bool exists(const char* path) {
    struct stat st {};
    return stat(path, &st) == 0;
}

std::string startError(const std::string& uri) {
    auto button = openButton(uri, ButtonConfig{});
    if (!button) return "open failed: " + button.error();
    EXPECT_EQ((*button)->fd(), -1);  // nothing to poll before start()
    const Status st = (*button)->start();
    return st.ok() ? "started" : st.error();
}

TEST(GpiodButton, AbsentChipFailsWithOneLine) {
    if (exists("/dev/gpiochip0")) GTEST_SKIP() << "/dev/gpiochip0 exists on this machine";
    EXPECT_EQ(startError("gpiod:gpiochip0:17"),
              "button gpiod:gpiochip0:17: cannot open /dev/gpiochip0: No such file or directory "
              "(no such GPIO chip: see gpiodetect; access needs group 'gpio')");
}

TEST(GpiodButton, ChipNumberAndPathNameTheSameDevice) {
    if (exists("/dev/gpiochip4")) GTEST_SKIP() << "/dev/gpiochip4 exists on this machine";
    EXPECT_EQ(startError("gpiod:4:17"),
              "button gpiod:4:17: cannot open /dev/gpiochip4: No such file or directory "
              "(no such GPIO chip: see gpiodetect; access needs group 'gpio')");
    EXPECT_EQ(startError("gpiod:/dev/gpiochip4:GPIO17"),
              "button gpiod:/dev/gpiochip4:GPIO17: cannot open /dev/gpiochip4: No such file or "
              "directory (no such GPIO chip: see gpiodetect; access needs group 'gpio')");
}

TEST(GpiodButton, DeviceThatIsNotAGpioChip) {
    EXPECT_EQ(startError("gpiod:/dev/null:17"),
              "button gpiod:/dev/null:17: /dev/null is not a GPIO chip");
}

TEST(GpiodButton, UnknownChipLabel) {
    EXPECT_EQ(startError("gpiod:pinctrl-rp1:17"),
              "button gpiod:pinctrl-rp1:17: no GPIO chip labelled 'pinctrl-rp1'");
}

TEST(GpiodButton, ProcessExitsWithOneLineWhenTheChipIsAbsent) {
    if (exists("/dev/gpiochip0")) GTEST_SKIP() << "/dev/gpiochip0 exists on this machine";
    if (!proc::mirrorBuilt()) GTEST_SKIP() << "avatar-mirror is not built";
    const auto run = proc::runMirror("--camera " + proc::clipCamera() +
                                     " --display none --button gpiod:gpiochip0:17 --frames 1");
    EXPECT_NE(run.exitCode, 0);
    const std::string lines = proc::ownLines(run.output);
    const std::string expected =
        "avatar-mirror: error: button gpiod:gpiochip0:17: cannot open /dev/gpiochip0: No such "
        "file or directory (no such GPIO chip: see gpiodetect; access needs group 'gpio')\n";
    ASSERT_GE(lines.size(), expected.size()) << lines;
    EXPECT_EQ(lines.substr(lines.size() - expected.size()), expected);  // the last line
}

TEST(GpiodButton, UriIsChecked) {
    EXPECT_EQ(openButton("gpiod:17", ButtonConfig{}).error(),
              "button gpiod:17: expected gpiod:CHIP:LINE, e.g. gpiod:gpiochip0:17");
    EXPECT_EQ(openButton("gpiod:gpiochip0:17?bias=up", ButtonConfig{}).error(),
              "button gpiod:gpiochip0:17?bias=up: bias='up' is not one of pull-up, pull-down, "
              "disabled, as-is");
    EXPECT_EQ(openButton("gpiod:gpiochip0:17?pull=up", ButtonConfig{}).error(),
              "button: URI 'gpiod:gpiochip0:17?pull=up': unknown parameter 'pull' (known: bias, "
              "active_low)");
    EXPECT_TRUE(openButton("gpiod:gpiochip0:17?bias=pull-down&active_low=false", ButtonConfig{}));
}

}  // namespace
}  // namespace am::hal
