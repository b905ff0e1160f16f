// avatar-mirror: the appliance process. Failures become one logged line and an exit code
// here; below main() errors are values.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "app/config.h"
#include "app/log.h"
#include "app/mirror.h"
#include "app/options.h"
#include "app/run_files.h"
#include "app/status.h"
#include "core/standard_fds.h"

namespace {

// Set by the handlers, read by the main loop: a lock-free atomic store is all a handler does.
std::atomic<bool> gStop{false};
std::atomic<bool> gReload{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void onSignal(int) {
    gStop = true;
}
void onHangup(int) {
    gReload = true;
}

// Installed before anything slow (the tracker's assets take a while), so that no signal
// finds its default action, which for most is to end the process mid-write.
void installSignalHandlers() {
    struct sigaction action {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    for (const int sig : {SIGINT, SIGTERM, SIGXCPU}) sigaction(sig, &action, nullptr);
    struct sigaction hangup {};
    hangup.sa_handler = onHangup;
    sigemptyset(&hangup.sa_mask);
    hangup.sa_flags = SA_RESTART;
    sigaction(SIGHUP, &hangup, nullptr);
    // Signals that mean nothing here are ignored: by default each ends the process, which
    // would leave a torn CSV row and a partial out.y4m frame. SIGXFSZ ignored turns a file
    // over its size limit into a write error (EFBIG), reported as one.
    for (const int sig : {SIGPIPE, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGIO, SIGPWR,
                          SIGSTKFLT, SIGXFSZ})
        std::signal(sig, SIG_IGN);
    for (int sig = SIGRTMIN; sig <= SIGRTMAX; ++sig) std::signal(sig, SIG_IGN);
}

// What was printed to stdout reached it (a full disk, /dev/full or a closed pipe make the
// output incomplete, which is a failure).
int flushStdout() {
    if (std::fflush(stdout) == 0 && !std::ferror(stdout)) return am::app::kExitOk;
    std::fprintf(stderr, "avatar-mirror: stdout: write failed: %s\n", std::strerror(errno));
    return am::app::kExitFailure;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace am::app;
    if (!am::openStandardDescriptors()) return kExitFailure;
    installSignalHandlers();
    auto options = parseOptions(argc, argv);
    if (!options) {
        std::fprintf(stderr, "avatar-mirror: %s\n", options.error().c_str());
        return kExitUsage;
    }
    if (options->help) {
        std::fputs(usageText(), stdout);
        return flushStdout();
    }
    if (options->version) {
        std::printf("avatar-mirror %s\n", AM_VERSION);
        return flushStdout();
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
            std::fprintf(
                stderr, "avatar-mirror: no status file: [log] status is not set in %s\n",
                path.empty() ? "the built-in configuration (give --config FILE)" : path.c_str());
            return kExitUsage;
        }
        std::string error;
        const int code = printStatus(config.log.status, stdout, error);
        if (!error.empty()) std::fprintf(stderr, "avatar-mirror: %s\n", error.c_str());
        return code;
    }
    if (options->printConfig) {
        std::fputs(printConfig(config).c_str(), stdout);
        return flushStdout();
    }
    if (auto s = checkRunFiles(config, path, options->trackCsv.value_or("")); !s) {
        std::fprintf(stderr, "avatar-mirror: %s\n", s.error().c_str());
        return kExitUsage;
    }
    LogLevel level = LogLevel::Info;
    parseLogLevel(config.log.level.c_str(), level);  // the loader has checked the name
    setLogLevel(level);

    RunLimits limits;
    limits.frames = options->frames;
    limits.trackCsv = options->trackCsv.value_or("");
    Reload reload;
    reload.requested = &gReload;
    reload.load = load;
    reload.path = path;
    return runMirror(config, limits, gStop, reload);
}
