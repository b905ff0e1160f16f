// avatar-mirror: the appliance process. Failures become one logged line and an exit code
// here; below main() errors are values.
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "app/config.h"
#include "app/log.h"
#include "app/mirror.h"
#include "app/options.h"
#include "app/status.h"

namespace {

// Set by the handlers, read by the main loop: a lock-free atomic store is all a handler does.
std::atomic<bool> gStop{false};
std::atomic<bool> gReload{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void onSignal(int) { gStop = true; }
void onHangup(int) { gReload = true; }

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

    std::error_code ec;
    const std::string path = options->configPath.value_or(
        std::filesystem::exists(AM_INSTALL_CONFIG, ec) ? AM_INSTALL_CONFIG : "");
    // The file, then the command line over it: at start and again at each SIGHUP.
    auto load = [&]() -> am::Result<Config> {
        Config c;
        if (!path.empty())
            if (auto s = loadConfigFile(path, c); !s) return am::Error{s.error()};
        if (options->camera) c.camera.uri = *options->camera;
        if (options->truthCsv) c.camera.device.truthCsv = *options->truthCsv;
        if (options->display) c.display.uri = *options->display;
        if (options->button) c.button.uri = *options->button;
        return c;
    };
    auto loaded = load();
    if (!loaded) {
        std::fprintf(stderr, "avatar-mirror: %s\n", loaded.error().c_str());
        return kExitUsage;
    }
    const Config& config = *loaded;

    if (options->status) {
        if (config.log.status.empty()) {
            std::fprintf(stderr, "avatar-mirror: no status file: [log] status is not set in %s\n",
                         path.empty() ? "the built-in configuration (give --config FILE)"
                                      : path.c_str());
            return kExitUsage;
        }
        std::string error;
        const int code = printStatus(config.log.status, stdout, error);
        if (!error.empty()) std::fprintf(stderr, "avatar-mirror: %s\n", error.c_str());
        return code;
    }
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
    struct sigaction hangup {};
    hangup.sa_handler = onHangup;
    sigemptyset(&hangup.sa_mask);
    hangup.sa_flags = SA_RESTART;
    sigaction(SIGHUP, &hangup, nullptr);
    std::signal(SIGPIPE, SIG_IGN);

    RunLimits limits;
    limits.frames = options->frames;
    limits.trackCsv = options->trackCsv.value_or("");
    Reload reload;
    reload.requested = &gReload;
    reload.load = load;
    reload.path = path;
    return runMirror(config, limits, gStop, reload);
}
