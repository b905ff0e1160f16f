#include "app/mirror.h"

#include <GLES3/gl3.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <future>
#include <mutex>
#include <thread>

#include "app/frame_adapter.h"
#include "app/latency.h"
#include "app/latest_ring.h"
#include "app/log.h"
#include "app/run_files.h"
#include "app/status.h"
#include "app/track_csv.h"
#include "core/clock.h"
#include "render/avatar.h"
#include "render/camera_quad.h"
#include "vision/tracker.h"

#ifdef AM_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace am::app {
namespace {

// Time spent in one stage, summed between two statistics lines.
struct StageTime {
    std::atomic<int64_t> sumUs{0};
    std::atomic<int64_t> maxUs{0};
    std::atomic<int64_t> count{0};

    void add(int64_t us) {
        sumUs.fetch_add(us, std::memory_order_relaxed);
        count.fetch_add(1, std::memory_order_relaxed);
        int64_t m = maxUs.load(std::memory_order_relaxed);
        while (us > m && !maxUs.compare_exchange_weak(m, us, std::memory_order_relaxed)) {
        }
    }
    // Mean and max in ms since the last call, and resets.
    void take(double& meanMs, double& maxMs) {
        const int64_t n = count.exchange(0), s = sumUs.exchange(0), m = maxUs.exchange(0);
        meanMs = n ? static_cast<double>(s) / n / 1000.0 : 0;
        maxMs = static_cast<double>(m) / 1000.0;
    }
};

struct Counters {
    std::atomic<long> captured{0}, dropped{0}, corrupt{0}, processed{0}, rendered{0};
    std::atomic<long> stalls{0}, reconnects{0};
    std::atomic<long> displayLosses{0};   // presents that found the display gone
    std::atomic<long> cameraRestarts{0};  // successful camera starts after the first
    std::atomic<long> visitors{0};        // tracks started (see kSameVisitorUs)
    std::atomic<int> state{static_cast<int>(vision::TrackState::Search)};
    StageTime track, draw, present, latency;
};

// A track that starts within this long of the last one's end is the same visitor (the
// tracker lost them for a moment); later, another visitor. Camera time (the frames'
// timestamps): a consumer-paced simulated camera's clip time, so that a run counts the
// visitors of the clip however fast this machine plays it.
constexpr int64_t kSameVisitorUs = 3'000'000;
// Percentiles are taken over the last minute.
constexpr int64_t kWindowUs = 60'000'000;
// Waiting for the frames of a replaced camera to come back before freeing it.
constexpr int64_t kDrainTimeoutUs = 2'000'000;
// A display that went away is tried again this often (opening a card that is not there
// fails at once; one that is there but unplugged fails in the mode set, bounded).
constexpr int kDisplayRetryMs = 1000;

vision::TrackerParams trackerParams(const Config& config) {
    vision::TrackerParams p;
    p.detectEvery = config.tracker.detectEvery;
    p.focalPx = config.tracker.focalPx;
    p.headRadiusMm = config.tracker.headRadiusMm;
    p.detector.eigenCount = config.tracker.eigenCount;
    p.features.smooth = config.features.smoothing;
    p.features.smoothing = {config.features.minCutoffHz, config.features.beta,
                            config.features.dCutoffHz};
    return p;
}

bool sameCameraDevice(const CameraSection& a, const CameraSection& b) {
    return a.uri == b.uri && a.device.width == b.device.width &&
           a.device.height == b.device.height && a.device.fps == b.device.fps &&
           a.device.bufferCount == b.device.bufferCount && a.device.truthCsv == b.device.truthCsv;
}

// The local calendar day, for "visitors today".
int localDay(time_t t) {
    tm local{};
    localtime_r(&t, &local);
    return (local.tm_year + 1900) * 1000 + local.tm_yday;
}

// systemd's notify protocol: READY once up, STATUS on changes, and the watchdog.
class Notifier {
public:
    Notifier() {
#ifdef AM_HAVE_SYSTEMD
        uint64_t usec = 0;
        if (sd_watchdog_enabled(0, &usec) > 0) watchdogPeriodUs_ = static_cast<int64_t>(usec / 2);
#endif
    }
    void ready() {
        notify("READY=1\nSTATUS=running");
    }
    void status(const char* text) {
        char line[160];
        std::snprintf(line, sizeof line, "STATUS=%s", text);
        notify(line);
    }
    void stopping() {
        notify("STOPPING=1");
    }
    // Call from the main loop; pings at half the watchdog period.
    void tick(int64_t nowUs) {
        if (watchdogPeriodUs_ <= 0 || nowUs - lastPingUs_ < watchdogPeriodUs_) return;
        lastPingUs_ = nowUs;
        notify("WATCHDOG=1");
    }

private:
    static void notify([[maybe_unused]] const char* state) {
#ifdef AM_HAVE_SYSTEMD
        sd_notify(0, state);
#endif
    }
    int64_t watchdogPeriodUs_ = 0;
    int64_t lastPingUs_ = 0;
};

struct CaptureSlot {
    FrameRef frame;
};

struct ResultSlot {
    vision::TrackResult result;
    FrameRef frame;
};

enum class CaptureEnd { Running, EndOfClip, Failed, Stopped };

class Pipeline {
public:
    Pipeline(const Config& config, const RunLimits& limits, const std::atomic<bool>& stop,
             const Reload& reload)
        : config_(config),
          limits_(limits),
          externalStop_(stop),
          reload_(reload),
          captureCfg_(config.camera),
          renderDisplay_(config.display) {
        startUs_ = monotonicUs();
        statusSampleUs_ = startUs_;
        for (LatencyWindow& w : windows_) w.setEpoch(startUs_);
        if (!config_.log.status.empty())
            statusFile_ = std::make_unique<StatusFile>(config_.log.status);
        day_ = localDay(std::time(nullptr));
    }

    int run() {
        // Opening reads the URIs (the devices are opened by start()): a failure here is a bad
        // option or configuration, found before the tracker's assets are loaded.
        auto camera = hal::openCamera(config_.camera.uri, config_.camera.device);
        if (!camera) return failWith(camera.error(), kExitUsage);
        camera_ = std::move(*camera);
        auto display = hal::openDisplay(config_.display.uri, config_.display.device);
        if (!display) return failWith(display.error(), kExitUsage);
        display_ = std::move(*display);
        auto button = hal::openButton(config_.button.uri, config_.button.device);
        if (!button) return failWith(button.error(), kExitUsage);
        button_ = std::move(*button);

        const std::string assets = resolveAssetsDir(config_);
        auto tracker = vision::Tracker::create(assets, trackerParams(config_));
        if (!tracker) return failWith(tracker.error());
        tracker_ = std::move(*tracker);
        if (!limits_.trackCsv.empty())
            if (auto s = csv_.open(limits_.trackCsv); !s) return failWith(s.error());

        if (auto s = camera_->start(); !s) return failWith(s.error());
        const hal::CameraInfo ci = camera_->info();
        log(LogLevel::Info, "camera %s: %dx%d %s at %.2f fps", config_.camera.uri.c_str(), ci.width,
            ci.height, std::string(toString(ci.format)).c_str(), ci.fps);
        if (ci.focalPx > 0 && ci.focalPx != config_.tracker.focalPx) {
            log(LogLevel::Info, "tracker: focal length %.1f px from the camera (config says %.1f)",
                ci.focalPx, config_.tracker.focalPx);
            tracker_->setFocalPx(ci.focalPx);
            cameraFocalPx_ = ci.focalPx;
        }
        if (auto s = button_->start(); !s) return failWith(s.error());

        if (display_->drawable() && config_.avatar.scene == "avatar") {
            auto avatar = loadAvatar(assets, config_.avatar);
            if (!avatar) return failWith(avatar.error());
            avatar_ = std::move(*avatar);
        }
        if (auto s = startRender(); !s) return failWith(s.error());
        processThread_ = std::thread([this] { processLoop(); });
        captureThread_ = std::thread([this] { captureLoop(); });
        notifier_.ready();

        const int code = mainLoop();

        stop_ = true;
        notifier_.stopping();
        captureRing_.wake();
        resultRing_.wake();
        if (captureThread_.joinable()) captureThread_.join();
        if (processThread_.joinable()) processThread_.join();
        if (renderThread_.joinable()) renderThread_.join();
        camera_->stop();
        if (auto s = csv_.close(); !s) return failWith(s.error());
        // captured = processed + dropped + unused (taken from the camera but still in the
        // ring at the stop, e.g. past --frames N); damaged frames are counted apart, as
        // corrupt, and never captured. ("unused": tests/hw/guest-tests.sh finds each count by
        // a greedy match on its name, so no name may end in another's.)
        const long captured = counters_.captured.load(), processed = counters_.processed.load(),
                   dropped = counters_.dropped.load();
        log(LogLevel::Info,
            "done: captured %ld, processed %ld, rendered %ld, dropped %ld, unused %ld, "
            "corrupt %ld, stalls %ld, reconnects %ld, display losses %ld, camera restarts %ld",
            captured, processed, counters_.rendered.load(), dropped, captured - processed - dropped,
            counters_.corrupt.load(), counters_.stalls.load(), counters_.reconnects.load(),
            counters_.displayLosses.load(), counters_.cameraRestarts.load());
        return code;
    }

private:
    // Starts the render thread on display_ (nothing for a display that draws nothing).
    // Main thread; the render thread is not running.
    Status startRender() {
        drawable_ = display_->drawable();
        if (!drawable_) return {};
        std::promise<Status> started;
        auto ready = started.get_future();
        renderActive_ = true;
        renderThread_ = std::thread([this, &started] { renderLoop(started); });
        Status s = ready.get();
        if (!s) {
            renderThread_.join();
            renderActive_ = false;
            drawable_ = false;
            return s;
        }
        log(LogLevel::Info, "display %s: %dx%d", renderDisplay_.uri.c_str(), display_->width(),
            display_->height());
        return {};
    }

    // Ends the render thread for a restart (main thread).
    void stopRender() {
        if (!renderThread_.joinable()) return;
        renderRestart_ = true;
        resultRing_.wake();
        renderThread_.join();
        renderRestart_ = false;
        renderActive_ = false;
    }

    Result<std::unique_ptr<render::Avatar>> loadAvatar(const std::string& assetsDir,
                                                       const AvatarSection& a) const {
        const auto rgb = [](const Colour& c) {
            return render::Rgb{static_cast<float>(c[0]), static_cast<float>(c[1]),
                               static_cast<float>(c[2])};
        };
        render::AvatarLook look;
        look.skin = rgb(a.skin);
        look.hair = rgb(a.hair);
        look.eye = rgb(a.eyes);
        look.lips = rgb(a.lips);
        look.background = rgb(a.background);
        render::RetargetParams retarget;
        retarget.mirror = a.mirror;
        retarget.gain = render::RetargetParams::filled(static_cast<float>(a.expressionGain));
        render::AvatarOptions options;
        options.motion.blinkIntervalS = static_cast<float>(a.blinkIntervalS);
        options.motion.breathPeriodS = static_cast<float>(a.breathPeriodS);
        if (!a.model.empty()) {
            auto prepared = render::Avatar::loadPrepared(a.model, look, retarget, options);
            if (prepared) return prepared;
            // A venue's avatar that cannot be drawn must not take the mirror down.
            log(LogLevel::Warn, "avatar.model: %s; drawing the built-in head",
                prepared.error().c_str());
        }
        // The built-in head is an installed asset like the tracker's: without it the mirror
        // cannot start.
        return render::Avatar::loadPrepared(assetsDir + "/avatars/builtin.bin", look, retarget,
                                            options);
    }

    int failWith(const std::string& message, int code = kExitFailure) {
        log(LogLevel::Error, "%s", message.c_str());
        return code;
    }

    int mainLoop() {
        int64_t lastStatsUs = monotonicUs();
        for (;;) {
            const int fd = button_->fd();
            if (fd >= 0) {
                pollfd p{fd, POLLIN, 0};
                ::poll(&p, 1, 10);
            } else {
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
            }
            int64_t now = monotonicUs();
            hal::ButtonEvent event;
            while (button_->poll(event, static_cast<uint64_t>(counters_.processed.load()), now)) {
                if (event == hal::ButtonEvent::Press) {
                    log(LogLevel::Info, "button: re-initialising the face template");
                    reinitRequested_ = true;
                } else {
                    log(LogLevel::Info, "button: long press, restarting the camera");
                    restartRequested_ = true;
                }
            }
            notifier_.tick(now);
            if (reload_.requested && reload_.requested->exchange(false)) {
                applyReload();
                now = monotonicUs();  // making a tracker or a display takes a while
            }
            if (trackerRetired_.exchange(false)) {
                std::lock_guard<std::mutex> lock(pendingMutex_);
                // The replaced one: freed here, off the process thread's path.
                if (!trackerPending_) pendingTracker_.reset();
            }
            if (config_.log.statsEveryS > 0 &&
                now - lastStatsUs >= config_.log.statsEveryS * 1000000LL) {
                logStats(static_cast<double>(now - lastStatsUs) / 1e6, now);
                lastStatsUs = now;
            }
            if (statusFile_ && now - lastStatusUs_ >= 1000000) {
                writeStatus(now);
                lastStatusUs_ = now;
            }
            if (fatal_) return kExitFailure;
            if (externalStop_) {
                log(LogLevel::Info, "stopping on request");
                return kExitOk;
            }
            if (limitReached_) return kExitOk;
            const bool pipelineDone = drawable_ ? renderDone_.load() : processDone_.load();
            if (pipelineDone) return captureEnd_ == CaptureEnd::Failed ? kExitFailure : kExitOk;
        }
    }

    // --- configuration reload (main thread) ------------------------------------------------

    void applyReload() {
        if (!reload_.load) return;
        if (reload_.path.empty()) {
            log(LogLevel::Info,
                "reload: no configuration file (built-in defaults): nothing to read");
            return;
        }
        const char* path = reload_.path.c_str();
        auto loaded = reload_.load();
        if (!loaded) {
            ++reloadFailures_;
            log(LogLevel::Warn, "%s; keeping the running configuration", loaded.error().c_str());
            return;
        }
        Config& next = *loaded;
        const std::vector<std::string> changed = changedKeys(config_, next);
        if (changed.empty() && next.camera.device.truthCsv == config_.camera.device.truthCsv) {
            ++reloads_;
            log(LogLevel::Info, "config %s reloaded: nothing changed", path);
            return;
        }
        auto changedIn = [&](std::initializer_list<const char*> prefixes) {
            for (const std::string& key : changed)
                for (const char* prefix : prefixes)
                    if (key.rfind(prefix, 0) == 0) return true;
            return false;
        };
        const bool cameraDevice = !sameCameraDevice(config_.camera, next.camera);
        const bool cameraTimes = next.camera.timeoutMs != config_.camera.timeoutMs ||
                                 next.camera.restartDelayMs != config_.camera.restartDelayMs;
        const bool tracker = changedIn({"tracker.", "features.", "assets."});
        const bool render = changedIn({"display.", "avatar.", "assets."});
        const bool button = changedIn({"button."});

        // Everything that can fail is made before anything changes: a reload either applies
        // whole or not at all.
        auto refuse = [&](const std::string& why) {
            ++reloadFailures_;
            log(LogLevel::Warn, "config %s: %s; keeping the running configuration", path,
                why.c_str());
        };
        if (auto s = checkRunFiles(next, reload_.path, limits_.trackCsv); !s)
            return refuse(s.error());
        std::unique_ptr<hal::Camera> camera;
        if (cameraDevice) {
            auto c = hal::openCamera(next.camera.uri, next.camera.device);
            if (!c) return refuse("camera.uri: " + c.error());
            camera = std::move(*c);
        }
        std::unique_ptr<vision::Tracker> newTracker;
        if (tracker) {
            auto t = vision::Tracker::create(resolveAssetsDir(next), trackerParams(next));
            if (!t) return refuse(t.error());
            newTracker = std::move(*t);
            if (cameraFocalPx_ > 0) newTracker->setFocalPx(cameraFocalPx_);
        }
        std::unique_ptr<hal::Display> display;
        std::unique_ptr<render::Avatar> avatar;
        if (render) {
            auto d = hal::openDisplay(next.display.uri, next.display.device);
            if (!d) return refuse("display.uri: " + d.error());
            display = std::move(*d);
            if (display->drawable() && next.avatar.scene == "avatar") {
                auto a = loadAvatar(resolveAssetsDir(next), next.avatar);
                if (!a) return refuse(a.error());
                avatar = std::move(*a);
            }
        }
        std::unique_ptr<hal::Button> newButton;
        if (button) {
            auto b = hal::openButton(next.button.uri, next.button.device);
            if (!b) return refuse("button.uri: " + b.error());
            newButton = std::move(*b);
        }

        std::string keys, restarts;
        for (const std::string& key : changed) keys += (keys.empty() ? "" : ", ") + key;
        const std::pair<bool, const char*> parts[] = {{cameraDevice, "camera"},
                                                      {tracker, "tracker"},
                                                      {render, "display"},
                                                      {button, "button"}};
        for (const auto& [on, name] : parts)
            if (on) restarts += (restarts.empty() ? "" : ", ") + std::string(name);
        log(LogLevel::Info, "config %s reloaded: %s changed; restarting %s", path, keys.c_str(),
            restarts.empty() ? "nothing" : restarts.c_str());
        ++reloads_;

        LogLevel level = LogLevel::Info;
        parseLogLevel(next.log.level.c_str(), level);
        setLogLevel(level);
        if (next.log.status != config_.log.status)
            statusFile_ =
                next.log.status.empty() ? nullptr : std::make_unique<StatusFile>(next.log.status);
        if (cameraDevice || cameraTimes) {
            std::lock_guard<std::mutex> lock(pendingMutex_);
            pendingCamera_ = next.camera;
            if (camera) pendingCameraDevice_ = std::move(camera);
            cameraPending_ = true;
        }
        if (newTracker) {
            std::lock_guard<std::mutex> lock(pendingMutex_);
            pendingTracker_ = std::move(newTracker);
            trackerPending_ = true;
        }
        if (newButton) {
            button_ = std::move(newButton);
            if (auto s = button_->start(); !s) {
                log(LogLevel::Warn, "%s; running without a button", s.error().c_str());
                if (auto none = hal::openButton("none", next.button.device))
                    button_ = std::move(*none);
            }
        }
        const std::string previousDisplay = config_.display.uri;
        config_ = next;
        if (render) {
            stopRender();
            avatar_ = std::move(avatar);
            display_ = std::move(display);
            renderDisplay_ = next.display;
            if (auto s = startRender(); !s) {
                log(LogLevel::Error, "%s (display changed from %s by a reload)", s.error().c_str(),
                    previousDisplay.c_str());
                fatal_ = true;
            }
        }
    }

    // --- statistics and the status file (main thread) -------------------------------------

    void takePercentiles(int64_t now, Percentiles (&out)[kStageCount]) {
        for (int s = 0; s < kStageCount; ++s)
            out[s] = windows_[s].percentiles(now, kWindowUs, scratch_);
    }

    void writeStatus(int64_t now) {
        StatusReport r;
        r.version = AM_VERSION;
        r.pid = static_cast<long>(::getpid());
        timespec wall{};
        clock_gettime(CLOCK_REALTIME, &wall);
        r.writtenUnixMs = static_cast<int64_t>(wall.tv_sec) * 1000 + wall.tv_nsec / 1000000;
        r.uptimeS = static_cast<double>(now - startUs_) / 1e6;
        r.state = vision::toString(static_cast<vision::TrackState>(counters_.state.load()));
        const long visitors = counters_.visitors.load();
        if (const int today = localDay(wall.tv_sec); today != day_) {
            day_ = today;
            visitorsAtMidnight_ = visitors;
        }
        r.visitorsToday = visitors - visitorsAtMidnight_;
        r.visitorsTotal = visitors;
        r.captured = counters_.captured.load();
        r.processed = counters_.processed.load();
        r.rendered = counters_.rendered.load();
        const double dt = static_cast<double>(now - statusSampleUs_) / 1e6;
        if (dt > 0) {
            r.fpsIn = (r.captured - statusCaptured_) / dt;
            r.fpsProcessed = (r.processed - statusProcessed_) / dt;
            r.fpsOut =
                (drawable_ ? r.rendered - statusRendered_ : r.processed - statusProcessed_) / dt;
        }
        statusSampleUs_ = now;
        statusCaptured_ = r.captured;
        statusProcessed_ = r.processed;
        statusRendered_ = r.rendered;
        r.windowS = static_cast<int>(kWindowUs / 1000000);
        takePercentiles(now, r.latency);
        r.dropped = counters_.dropped.load();
        r.corrupt = counters_.corrupt.load();
        r.cameraUri = config_.camera.uri.c_str();
        r.cameraRestarts = counters_.cameraRestarts.load();
        r.cameraStalls = counters_.stalls.load();
        r.cameraReconnects = counters_.reconnects.load();
        r.configPath = reload_.path.c_str();
        r.reloads = reloads_;
        r.reloadFailures = reloadFailures_;
        const size_t n = formatStatusJson(r, statusText_, sizeof statusText_);
        Status s = n > 0 ? statusFile_->write(statusText_, n)
                         : Status(fail("status " + statusFile_->path() + ": report too long"));
        if (!s && !statusFailing_)
            log(LogLevel::Warn, "%s (retrying every second)", s.error().c_str());
        else if (s && statusFailing_)
            log(LogLevel::Info, "status %s: written", statusFile_->path().c_str());
        statusFailing_ = !s;
    }

    void logStats(double seconds, int64_t now) {
        double trackMean, trackMax, drawMean, drawMax, presentMean, presentMax, latMean, latMax;
        counters_.track.take(trackMean, trackMax);
        counters_.draw.take(drawMean, drawMax);
        counters_.present.take(presentMean, presentMax);
        counters_.latency.take(latMean, latMax);
        const long rendered = counters_.rendered.load();
        const long processed = counters_.processed.load();
        Percentiles p[kStageCount];
        takePercentiles(now, p);
        char pct[512];
        size_t used = 0;
        for (int s = 0; s < kStageCount && used < sizeof pct; ++s) {
            const int n = p[s].samples > 0
                              ? std::snprintf(pct + used, sizeof pct - used, "%s%s %.2f/%.2f/%.2f",
                                              s ? ", " : "", stageLabel(s), p[s].p50Ms, p[s].p95Ms,
                                              p[s].p99Ms)
                              : std::snprintf(pct + used, sizeof pct - used, "%s%s -",
                                              s ? ", " : "", stageLabel(s));
            used += n > 0 ? static_cast<size_t>(n) : 0;
        }
        log(LogLevel::Info,
            "stats: %.1f fps processed, %.1f fps rendered; ms mean/max: track %.2f/%.2f, draw "
            "%.2f/%.2f, present %.2f/%.2f, capture-to-present %.1f/%.1f; dropped %ld, corrupt %ld; "
            "ms p50/p95/p99 over %d s: %s",
            (processed - lastProcessed_) / seconds, (rendered - lastRendered_) / seconds, trackMean,
            trackMax, drawMean, drawMax, presentMean, presentMax, latMean, latMax,
            counters_.dropped.load(), counters_.corrupt.load(),
            static_cast<int>(kWindowUs / 1000000), pct);
        lastProcessed_ = processed;
        lastRendered_ = rendered;
    }

    // --- capture thread -----------------------------------------------------------------

    void captureLoop() {
        int64_t lastFrameUs = monotonicUs();
        while (!stop_) {
            if (cameraPending_.load(std::memory_order_acquire)) {
                applyCameraChange();
                lastFrameUs = monotonicUs();
                continue;  // stopped again, or another change came meanwhile: look again
            }
            if (restartRequested_.exchange(false)) {
                restartCamera("restart requested by the button");
                lastFrameUs = monotonicUs();
                continue;
            }
            FrameRef frame;
            const hal::CaptureStatus st = camera_->capture(frame, 100);
            const int64_t now = monotonicUs();
            switch (st) {
                case hal::CaptureStatus::Ok: {
                    lastFrameUs = now;
                    if (frame->corrupt) {
                        // A damaged buffer is dropped, never tracked or shown. The 1st,
                        // 2nd, 4th, 8th... is logged, so a failing camera cannot flood the
                        // journal; the statistics line carries the running count.
                        const long damaged = counters_.corrupt.fetch_add(1) + 1;
                        if ((damaged & (damaged - 1)) == 0)
                            log(LogLevel::Warn, "camera: dropped damaged frame %llu (%ld so far)",
                                static_cast<unsigned long long>(frame->sequence), damaged);
                        continue;
                    }
                    counters_.captured.fetch_add(1, std::memory_order_relaxed);
                    captureRing_.back().frame = std::move(frame);
                    if (!captureRing_.publish()) counters_.dropped.fetch_add(1);
                    captureRing_.back().frame.reset();  // a dropped frame goes back at once
                    break;
                }
                case hal::CaptureStatus::Starved:
                    // Every buffer is held downstream (a slow renderer under pace=consumer,
                    // a stage busy for longer than timeout_ms): the camera has nothing to
                    // fill, so this is no stall. Its clock starts again once a buffer is free.
                    lastFrameUs = now;
                    break;
                case hal::CaptureStatus::Timeout:
                    if (now - lastFrameUs > captureCfg_.timeoutMs * 1000LL) {
                        counters_.stalls.fetch_add(1);
                        log(LogLevel::Warn, "camera %s: no frame for %lld ms, restarting",
                            captureCfg_.uri.c_str(),
                            static_cast<long long>((now - lastFrameUs) / 1000));
                        restartCamera("stall");
                        lastFrameUs = monotonicUs();
                    }
                    break;
                case hal::CaptureStatus::Disconnected:
                    log(LogLevel::Warn, "%s; waiting for it to come back",
                        camera_->error().c_str());
                    notifier_.status("camera disconnected");
                    reconnectCamera();
                    lastFrameUs = monotonicUs();
                    break;
                case hal::CaptureStatus::EndOfStream:
                    log(LogLevel::Info, "camera %s: end of clip", captureCfg_.uri.c_str());
                    finishCapture(CaptureEnd::EndOfClip);
                    return;
                case hal::CaptureStatus::Error:
                    log(LogLevel::Error, "%s", camera_->error().c_str());
                    fatal_ = true;
                    finishCapture(CaptureEnd::Failed);
                    return;
            }
        }
        finishCapture(CaptureEnd::Stopped);
    }

    void finishCapture(CaptureEnd end) {
        captureEnd_ = end;
        captureRing_.wake();
    }

    void restartCamera(const char* why) {
        camera_->stop();
        if (auto s = camera_->start(); !s) {
            log(LogLevel::Warn, "camera restart (%s) failed: %s", why, s.error().c_str());
            reconnectCamera();
        } else {
            counters_.cameraRestarts.fetch_add(1);
        }
    }

    // A reload changed the camera section: new timeouts are taken as they are; a new device
    // (URI, size, rate, buffers) replaces the camera. The old one's frames may still be in
    // the rings and the stages' hands, so it is freed only once they have all come back.
    void applyCameraChange() {
        std::unique_ptr<hal::Camera> next;
        {
            std::lock_guard<std::mutex> lock(pendingMutex_);
            cameraPending_ = false;
            captureCfg_ = pendingCamera_;
            next = std::move(pendingCameraDevice_);
        }
        if (!next) return;
        camera_->stop();
        std::unique_ptr<hal::Camera> old = std::exchange(camera_, std::move(next));
        if (!drainFrames()) {
            log(LogLevel::Warn,
                "camera: the replaced camera's frames did not come back within %lld ms; "
                "keeping it until exit",
                static_cast<long long>(kDrainTimeoutUs / 1000));
            retiredCameras_.push_back(std::move(old));
        }
        old.reset();
        if (auto s = camera_->start(); !s) {
            log(LogLevel::Warn, "%s; waiting for it to come back", s.error().c_str());
            reconnectCamera();
            return;
        }
        counters_.cameraRestarts.fetch_add(1);
        const hal::CameraInfo ci = camera_->info();
        log(LogLevel::Info, "camera %s: %dx%d %s at %.2f fps (restarted by a reload)",
            captureCfg_.uri.c_str(), ci.width, ci.height, std::string(toString(ci.format)).c_str(),
            ci.fps);
    }

    // Pushes two empty slots through the capture ring (so no unconsumed slot keeps a frame
    // of the stopped camera) and waits until the process thread has done the same to the
    // result ring and the process and render threads have each been back at the top of
    // their loop, where they hold no frame. True when every frame is back.
    bool drainFrames() {
        for (int i = 0; i < 2; ++i) {
            captureRing_.back().frame.reset();
            captureRing_.publish();
            captureRing_.back().frame.reset();
        }
        // Only now: a process thread that sees the new generation finds no old frame left
        // in the capture ring (what it took before, it has dropped at the top of its loop).
        const uint64_t gen = cameraGen_.fetch_add(1, std::memory_order_acq_rel) + 1;
        const int64_t deadline = monotonicUs() + kDrainTimeoutUs;
        while (monotonicUs() < deadline && !stop_) {
            const bool processed = processFlushedGen_.load(std::memory_order_acquire) >= gen;
            const bool rendered = !renderActive_.load(std::memory_order_acquire) ||
                                  renderSeenGen_.load(std::memory_order_acquire) >= gen;
            if (processed && rendered) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        return false;
    }

    void reconnectCamera() {
        camera_->stop();
        std::string lastError;
        while (!stop_) {
            std::this_thread::sleep_for(std::chrono::milliseconds(captureCfg_.restartDelayMs));
            // A reload may bring the camera that works: the capture loop takes it.
            if (stop_ || cameraPending_.load(std::memory_order_acquire)) return;
            Status s = camera_->start();
            if (s) {
                counters_.reconnects.fetch_add(1);
                counters_.cameraRestarts.fetch_add(1);
                log(LogLevel::Info, "camera %s: back", captureCfg_.uri.c_str());
                notifier_.status("running");
                return;
            }
            if (s.error() != lastError) log(LogLevel::Warn, "%s", s.error().c_str());
            lastError = s.error();
        }
    }

    // --- process thread -----------------------------------------------------------------

    void processLoop() {
        FrameAdapter adapter;
        uint64_t flushedGen = 0;
        for (;;) {
            // Here this thread holds no frame. A replaced camera: clear the result ring's
            // unconsumed slots of its frames too, and say so (drainFrames()).
            const uint64_t gen = cameraGen_.load(std::memory_order_acquire);
            if (gen != flushedGen) {
                for (int i = 0; i < 2; ++i) {
                    resultRing_.back().frame.reset();
                    resultRing_.publish();
                    resultRing_.back().frame.reset();
                }
                flushedGen = gen;
                processFlushedGen_.store(gen, std::memory_order_release);
            }
            if (trackerPending_.load(std::memory_order_acquire)) {
                std::lock_guard<std::mutex> lock(pendingMutex_);
                std::swap(tracker_, pendingTracker_);  // the old one is freed by the main thread
                trackerPending_ = false;
                trackerRetired_ = true;
                faceShown_ = tracking_ = false;
            }
            if (!captureRing_.waitConsume(50)) {
                if (stop_) break;
                if (captureEnd_ == CaptureEnd::Running) continue;
                if (!captureRing_.consume()) break;  // drained: the camera has ended
            }
            FrameRef frame = std::move(captureRing_.front().frame);
            if (!frame) continue;  // an empty slot pushed by drainFrames()
            if (reinitRequested_.exchange(false)) tracker_->requestReinit();
            const int64_t t0 = monotonicUs();
            const vision::YuvView yuv = adapter.adapt(*frame);
            const vision::TrackResult& result = tracker_->process(yuv, frame->sequence);
            const int64_t t1 = monotonicUs();
            counters_.track.add(t1 - t0);
            windows_[kStageTrack].add(t1, t1 - t0);
            windows_[kStageCaptureToTrack].add(t1, t1 - frame->latencyOriginUs());
            reportFace(result);
            countVisitor(result, result.captureUs);
            if (auto s = csv_.write(result); !s) {
                log(LogLevel::Error, "%s", s.error().c_str());
                fatal_ = true;
                break;
            }
            if (drawable_.load(std::memory_order_acquire)) {
                ResultSlot& out = resultRing_.back();
                out.result = result;
                out.frame = std::move(frame);
                resultRing_.publish();
                resultRing_.back().frame.reset();
            }
            frame.reset();
            const long processed = counters_.processed.fetch_add(1) + 1;
            if (limits_.frames > 0 && processed >= limits_.frames) {
                limitReached_ = true;
                break;
            }
        }
        processDone_ = true;
        resultRing_.wake();
    }

    void countVisitor(const vision::TrackResult& r, int64_t cameraUs) {
        counters_.state.store(static_cast<int>(r.state), std::memory_order_relaxed);
        const bool tracking = r.state == vision::TrackState::Track;
        const bool returned =
            !visitorTracked_ && (!everTracked_ || cameraUs - trackEndUs_ > kSameVisitorUs);
        if (tracking && (returned || r.newVisitor))
            counters_.visitors.fetch_add(1, std::memory_order_relaxed);
        if (!tracking && visitorTracked_) trackEndUs_ = cameraUs;
        everTracked_ = everTracked_ || tracking;
        visitorTracked_ = tracking;
    }

    // One log line when a face appears, is tracked, is lost or goes; not one per frame.
    void reportFace(const vision::TrackResult& r) {
        if (r.state == vision::TrackState::Lost) {
            log(LogLevel::Info, "tracker: lost the face (%s)", r.lostReason);
            faceShown_ = false;
            tracking_ = false;
            return;
        }
        const bool tracking = r.state == vision::TrackState::Track;
        const bool found = r.face.w > 0;
        if (r.newVisitor)
            log(LogLevel::Info, "tracker: a nearer visitor took over, at %d,%d %dx%d", r.face.x,
                r.face.y, r.face.w, r.face.h);
        else if (tracking && !tracking_)
            log(LogLevel::Info, "tracker: tracking the face at %d,%d %dx%d (score %.2f)", r.face.x,
                r.face.y, r.face.w, r.face.h, static_cast<double>(r.confidence));
        else if (found && !faceShown_ && !tracking)
            log(LogLevel::Info, "tracker: face at %d,%d %dx%d (score %.2f)", r.face.x, r.face.y,
                r.face.w, r.face.h, static_cast<double>(r.confidence));
        else if (!found && faceShown_)
            log(LogLevel::Info, "tracker: no face");
        faceShown_ = found;
        tracking_ = tracking;
    }

    // --- render thread ------------------------------------------------------------------

    void renderLoop(std::promise<Status>& started) {
        if (auto s = display_->start(); !s) {
            started.set_value(s);
            return;
        }
        std::promise<Status>* first = &started;  // told once, by the first drawFrames()
        for (;;) {
            // GL objects live in drawFrames() and are deleted while the context is current.
            const Status lost = drawFrames(first);
            display_->stop();  // gives the CRTC back where the device still answers
            if (lost || stop_ || renderRestart_ || !awaitDisplay(lost.error())) break;
        }
        if (!renderRestart_) renderDone_ = true;
        renderActive_ = false;
    }

    // The display went away (a screen unplugged, the DRM device gone): tracking goes on,
    // the frames meant for the screen are dropped (a camera paced by its consumer must get
    // them back), and the display is tried again every kDisplayRetryMs; one line says it
    // went and one that it is back. False when the mirror stops meanwhile.
    bool awaitDisplay(const std::string& why) {
        counters_.displayLosses.fetch_add(1);
        log(LogLevel::Warn, "%s; tracking goes on, trying the display again every %d ms",
            why.c_str(), kDisplayRetryMs);
        notifier_.status("display lost");
        const int64_t lostUs = monotonicUs();
        int64_t nextTryUs = lostUs + kDisplayRetryMs * 1000LL;
        std::string lastError;
        for (;;) {
            renderSeenGen_.store(processFlushedGen_.load(std::memory_order_acquire),
                                 std::memory_order_release);  // holds no frame here
            if (stop_ || renderRestart_) return false;
            if (resultRing_.waitConsume(50)) {
                resultRing_.front().frame.reset();
            } else if (processDone_ && !resultRing_.consume()) {
                return false;  // the clip ended while the display was away
            } else {
                resultRing_.front().frame.reset();
            }
            if (monotonicUs() < nextTryUs) continue;
            Status s = display_->start();
            if (s) {
                log(LogLevel::Info, "display %s: back after %.1f s", renderDisplay_.uri.c_str(),
                    static_cast<double>(monotonicUs() - lostUs) / 1e6);
                notifier_.status("running");
                return true;
            }
            // Said once per new reason, not once per try.
            if (s.error() != lastError) log(LogLevel::Warn, "%s", s.error().c_str());
            lastError = s.error();
            nextTryUs = monotonicUs() + kDisplayRetryMs * 1000LL;
        }
    }

    // Draws until the mirror stops ({}) or the display fails (its error).
    Status drawFrames(std::promise<Status>*& started) {
        const auto setUp = [&](Status s) {
            if (started) started->set_value(s);
            const bool first = started != nullptr;
            started = nullptr;
            // A display back after a loss that cannot be set up is lost again.
            return first || s ? Status{} : s;
        };
        render::CameraQuad quad;
        if (auto s = quad.initGl(); !s) return setUp(s);
        if (avatar_)
            if (auto s = avatar_->initGl(); !s) return setUp(s);
        (void)setUp(Status{});
        FrameAdapter adapter;
        // On a display with vsync the avatar keeps moving (breathing, blinking) between
        // camera frames; a headless display draws once per tracked frame.
        const bool redrawIdle = avatar_ && display_->vsync();
        vision::TrackResult last;
        int imageW = 0, imageH = 0;
        int64_t captureUs = 0;
        for (;;) {
            // Here this thread holds no frame (drainFrames()).
            renderSeenGen_.store(processFlushedGen_.load(std::memory_order_acquire),
                                 std::memory_order_release);
            if (renderRestart_) break;
            bool fresh = resultRing_.waitConsume(redrawIdle ? 5 : 50);
            if (!fresh) {
                if (stop_) break;
                if (processDone_ && !(fresh = resultRing_.consume())) break;
                if (!fresh && !(redrawIdle && imageW > 0)) continue;
            }
            const int64_t t0 = monotonicUs();
            if (fresh) {
                ResultSlot& in = resultRing_.front();
                if (!in.frame) continue;
                const vision::YuvView yuv = adapter.adapt(*in.frame);
                quad.upload(yuv.y, yuv.u, yuv.v);
                captureUs = in.frame->latencyOriginUs();
                imageW = in.frame->width;
                imageH = in.frame->height;
                last = in.result;
                in.frame.reset();  // uploaded: the camera may have its buffer back
            }
            drawScene(quad, last, imageW, imageH, t0);
            const int64_t t1 = monotonicUs();
            counters_.draw.add(t1 - t0);
            windows_[kStageDraw].add(t1, t1 - t0);
            if (auto s = display_->present(); !s) {
                if (display_->lost()) {  // unplugged or gone: renderLoop() waits for it
                    if (avatar_) avatar_->releaseGl();
                    return s;
                }
                log(LogLevel::Error, "%s", s.error().c_str());
                fatal_ = true;
                break;
            }
            const int64_t t2 = monotonicUs();
            counters_.present.add(t2 - t1);
            windows_[kStagePresent].add(t2, t2 - t1);
            if (fresh) {
                counters_.latency.add(t2 - captureUs);
                windows_[kStageCaptureToPresent].add(t2, t2 - captureUs);
                counters_.rendered.fetch_add(1);
            }
        }
        if (avatar_) avatar_->releaseGl();
        return {};
    }

    // The avatar fills the screen with the mirrored camera image as an inset in the lower
    // right corner; with scene = "camera" the camera image alone fills it, letterboxed.
    void drawScene(const render::CameraQuad& quad, const vision::TrackResult& result, int imageW,
                   int imageH, int64_t nowUs) {
        const int w = display_->width(), h = display_->height();
        glBindFramebuffer(GL_FRAMEBUFFER, display_->framebuffer());
        glViewport(0, 0, w, h);
        glClearColor(0, 0, 0, 1);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        if (imageW <= 0 || imageH <= 0) return;
        if (!avatar_) {
            const double scale =
                std::min(static_cast<double>(w) / imageW, static_cast<double>(h) / imageH);
            const int qw = static_cast<int>(imageW * scale + 0.5);
            const int qh = static_cast<int>(imageH * scale + 0.5);
            quad.draw((w - qw) / 2, (h - qh) / 2, qw, qh, /*mirror=*/true);
            return;
        }
        render::AvatarInput input;
        input.visitorPresent = result.state == vision::TrackState::Track;
        input.head = result.pose;
        for (int i = 0; i < kFeatureCount; ++i) input.dv[i] = result.features[i].dv;
        input.timeS = static_cast<double>(nowUs) * 1e-6;
        avatar_->draw(input, 0, 0, w, h);
        if (renderDisplay_.inset) {
            const int iw = static_cast<int>(w * renderDisplay_.insetScale);
            const int ih = iw * imageH / imageW;
            const int margin = std::max(4, w / 80);
            quad.draw(w - iw - margin, margin, iw, ih, /*mirror=*/true);
        }
    }

    Config config_;  // the running configuration: the main thread's (each thread has its copy)
    const RunLimits& limits_;
    const std::atomic<bool>& externalStop_;
    const Reload& reload_;
    CameraSection captureCfg_;      // the capture thread's
    DisplaySection renderDisplay_;  // the render thread's (changed only while it is stopped)

    std::unique_ptr<hal::Camera> camera_;
    std::unique_ptr<hal::Display> display_;
    std::unique_ptr<hal::Button> button_;
    std::unique_ptr<vision::Tracker> tracker_;
    std::unique_ptr<render::Avatar> avatar_;  // GL objects made and freed on the render thread
    bool faceShown_ = false;
    bool tracking_ = false;
    TrackCsv csv_;
    Notifier notifier_;
    Counters counters_;
    long lastProcessed_ = 0, lastRendered_ = 0;
    bool visitorTracked_ = false, everTracked_ = false;  // process thread
    int64_t trackEndUs_ = 0;

    // The last minute of each stage's timings, and the status file (main thread).
    int64_t startUs_ = 0;
    LatencyWindow windows_[kStageCount];
    LatencyWindow::Scratch scratch_{};
    std::unique_ptr<StatusFile> statusFile_;
    char statusText_[8192];
    bool statusFailing_ = false;
    int64_t lastStatusUs_ = 0, statusSampleUs_ = 0;
    long statusCaptured_ = 0, statusProcessed_ = 0, statusRendered_ = 0;
    int day_ = 0;
    long visitorsAtMidnight_ = 0;
    long reloads_ = 0, reloadFailures_ = 0;

    // Handed from the main thread (a reload) to the capture and process threads.
    std::mutex pendingMutex_;
    CameraSection pendingCamera_;
    std::unique_ptr<hal::Camera> pendingCameraDevice_;
    std::unique_ptr<vision::Tracker> pendingTracker_;
    std::atomic<bool> cameraPending_{false}, trackerPending_{false}, trackerRetired_{false};
    std::atomic<double> cameraFocalPx_{0};
    std::vector<std::unique_ptr<hal::Camera>> retiredCameras_;  // capture thread; see drainFrames()
    std::atomic<uint64_t> cameraGen_{0}, processFlushedGen_{0}, renderSeenGen_{0};
    std::atomic<bool> drawable_{false}, renderActive_{false}, renderRestart_{false};

    LatestRing<CaptureSlot> captureRing_;
    LatestRing<ResultSlot> resultRing_;
    std::thread captureThread_, processThread_, renderThread_;

    std::atomic<bool> stop_{false};
    std::atomic<bool> fatal_{false};
    std::atomic<bool> limitReached_{false};
    std::atomic<bool> processDone_{false};
    std::atomic<bool> renderDone_{false};
    std::atomic<bool> reinitRequested_{false};
    std::atomic<bool> restartRequested_{false};
    std::atomic<CaptureEnd> captureEnd_{CaptureEnd::Running};
};

}  // namespace

int runMirror(const Config& config, const RunLimits& limits, const std::atomic<bool>& stop,
              const Reload& reload) {
    // On the heap: the latency windows are a few hundred KiB.
    auto pipeline = std::make_unique<Pipeline>(config, limits, stop, reload);
    return pipeline->run();
}

}  // namespace am::app
