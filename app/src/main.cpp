// avatar-mirror: the appliance process. Failures become one logged line and an exit code
// here; below main() errors are values.
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "app/config.h"
#include "app/log.h"
#include "app/mirror.h"
#include "app/options.h"

namespace {

std::atomic<bool> gStop{false};

void onSignal(int) { gStop = true; }

}  // namespace

int main(int argc, char** argv) {
    using namespace am::app;
    auto options = parseOptions(argc, argv);
    if (!options) {
        std::fprintf(stderr, "avatar-mirror: %s\n", options.error().c_str());
        return kExitUsage;
    }
    if (options->help) {
        std::fputs(usageText(), stdout);
        return kExitOk;
    }
    if (options->version) {
        std::printf("avatar-mirror %s\n", AM_VERSION);
        return kExitOk;
    }

    Config config;
    std::error_code ec;
    const std::string path = options->configPath.value_or(
        std::filesystem::exists(AM_INSTALL_CONFIG, ec) ? AM_INSTALL_CONFIG : "");
    if (!path.empty())
        if (auto s = loadConfigFile(path, config); !s) {
            std::fprintf(stderr, "avatar-mirror: %s\n", s.error().c_str());
            return kExitUsage;
        }
    if (options->camera) config.camera.uri = *options->camera;
    if (options->truthCsv) config.camera.device.truthCsv = *options->truthCsv;
    if (options->display) config.display.uri = *options->display;
    if (options->button) config.button.uri = *options->button;

    if (options->printConfig) {
        std::fputs(printConfig(config).c_str(), stdout);
        return kExitOk;
    }
    LogLevel level = LogLevel::Info;
    parseLogLevel(config.log.level.c_str(), level);  // the loader has checked the name
    setLogLevel(level);

    struct sigaction action {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    std::signal(SIGPIPE, SIG_IGN);

    RunLimits limits;
    limits.frames = options->frames;
    limits.trackCsv = options->trackCsv.value_or("");
    return runMirror(config, limits, gStop);
}
