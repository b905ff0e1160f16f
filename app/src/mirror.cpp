#include "app/mirror.h"

#include <GLES3/gl3.h>
#include <poll.h>

#include <algorithm>
#include <chrono>
#include <future>
#include <thread>

#include "app/frame_adapter.h"
#include "app/latest_ring.h"
#include "app/log.h"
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
    StageTime track, draw, present, latency;
};

// systemd's notify protocol: READY once up, STATUS on changes, and the watchdog.
class Notifier {
public:
    Notifier() {
#ifdef AM_HAVE_SYSTEMD
        uint64_t usec = 0;
        if (sd_watchdog_enabled(0, &usec) > 0) watchdogPeriodUs_ = static_cast<int64_t>(usec / 2);
#endif
    }
    void ready() { notify("READY=1\nSTATUS=running"); }
    void status(const char* text) {
        char line[160];
        std::snprintf(line, sizeof line, "STATUS=%s", text);
        notify(line);
    }
    void stopping() { notify("STOPPING=1"); }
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
    Pipeline(const Config& config, const RunLimits& limits, const std::atomic<bool>& stop)
        : config_(config), limits_(limits), externalStop_(stop) {}

    int run() {
        const std::string assets = resolveAssetsDir(config_);
        vision::TrackerParams trackerParams;
        trackerParams.detectEvery = config_.tracker.detectEvery;
        trackerParams.focalPx = config_.tracker.focalPx;
        trackerParams.headRadiusMm = config_.tracker.headRadiusMm;
        trackerParams.detector.eigenCount = config_.tracker.eigenCount;
        trackerParams.features.smooth = config_.features.smoothing;
        trackerParams.features.smoothing = {config_.features.minCutoffHz, config_.features.beta,
                                            config_.features.dCutoffHz};
        auto tracker = vision::Tracker::create(assets, trackerParams);
        if (!tracker) return failWith(tracker.error());
        tracker_ = std::move(*tracker);

        auto camera = hal::openCamera(config_.camera.uri, config_.camera.device);
        if (!camera) return failWith(camera.error());
        camera_ = std::move(*camera);
        auto display = hal::openDisplay(config_.display.uri, config_.display.device);
        if (!display) return failWith(display.error());
        display_ = std::move(*display);
        auto button = hal::openButton(config_.button.uri, config_.button.device);
        if (!button) return failWith(button.error());
        button_ = std::move(*button);
        if (!limits_.trackCsv.empty())
            if (auto s = csv_.open(limits_.trackCsv); !s) return failWith(s.error());

        if (auto s = camera_->start(); !s) return failWith(s.error());
        const hal::CameraInfo ci = camera_->info();
        log(LogLevel::Info, "camera %s: %dx%d %s at %.2f fps", config_.camera.uri.c_str(),
            ci.width, ci.height, std::string(toString(ci.format)).c_str(), ci.fps);
        if (ci.focalPx > 0 && ci.focalPx != config_.tracker.focalPx) {
            log(LogLevel::Info, "tracker: focal length %.1f px from the camera (config says %.1f)",
                ci.focalPx, config_.tracker.focalPx);
            tracker_->setFocalPx(ci.focalPx);
        }
        if (auto s = button_->start(); !s) return failWith(s.error());

        if (display_->drawable() && config_.avatar.scene == "avatar") {
            auto avatar = loadAvatar(assets + "/avatar");
            if (!avatar) return failWith(avatar.error());
            avatar_ = std::move(*avatar);
        }
        if (display_->drawable()) {
            std::promise<Status> started;
            auto ready = started.get_future();
            renderThread_ = std::thread([this, &started] { renderLoop(started); });
            Status s = ready.get();
            if (!s) {
                renderThread_.join();
                return failWith(s.error());
            }
            log(LogLevel::Info, "display %s: %dx%d", config_.display.uri.c_str(),
                display_->width(), display_->height());
        }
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
        log(LogLevel::Info, "done: captured %ld, processed %ld, rendered %ld, dropped %ld, "
            "corrupt %ld, stalls %ld, reconnects %ld",
            counters_.captured.load(), counters_.processed.load(), counters_.rendered.load(),
            counters_.dropped.load(), counters_.corrupt.load(), counters_.stalls.load(),
            counters_.reconnects.load());
        return code;
    }

private:
    Result<std::unique_ptr<render::Avatar>> loadAvatar(const std::string& dir) const {
        const AvatarSection& a = config_.avatar;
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
        return render::Avatar::load(dir, look, retarget, options);
    }

    int failWith(const std::string& message) {
        log(LogLevel::Error, "%s", message.c_str());
        return kExitFailure;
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
            const int64_t now = monotonicUs();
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
            if (config_.log.statsEveryS > 0 && now - lastStatsUs >= config_.log.statsEveryS * 1000000LL) {
                logStats(static_cast<double>(now - lastStatsUs) / 1e6);
                lastStatsUs = now;
            }
            if (fatal_) return kExitFailure;
            if (externalStop_) {
                log(LogLevel::Info, "stopping on request");
                return kExitOk;
            }
            if (limitReached_) return kExitOk;
            const bool pipelineDone = display_->drawable() ? renderDone_.load() : processDone_.load();
            if (pipelineDone) return captureEnd_ == CaptureEnd::Failed ? kExitFailure : kExitOk;
        }
    }

    void logStats(double seconds) {
        double trackMean, trackMax, drawMean, drawMax, presentMean, presentMax, latMean, latMax;
        counters_.track.take(trackMean, trackMax);
        counters_.draw.take(drawMean, drawMax);
        counters_.present.take(presentMean, presentMax);
        counters_.latency.take(latMean, latMax);
        const long rendered = counters_.rendered.load();
        const long processed = counters_.processed.load();
        log(LogLevel::Info,
            "stats: %.1f fps processed, %.1f fps rendered; ms mean/max: track %.2f/%.2f, draw "
            "%.2f/%.2f, present %.2f/%.2f, capture-to-present %.1f/%.1f; dropped %ld, corrupt %ld",
            (processed - lastProcessed_) / seconds, (rendered - lastRendered_) / seconds,
            trackMean, trackMax, drawMean, drawMax, presentMean, presentMax, latMean, latMax,
            counters_.dropped.load(), counters_.corrupt.load());
        lastProcessed_ = processed;
        lastRendered_ = rendered;
    }

    // --- capture thread -----------------------------------------------------------------

    void captureLoop() {
        int64_t lastFrameUs = monotonicUs();
        long corruptLogged = 0;
        while (!stop_) {
            if (restartRequested_.exchange(false)) {
                restartCamera("restart requested by the button");
                lastFrameUs = monotonicUs();
            }
            FrameRef frame;
            const hal::CaptureStatus st = camera_->capture(frame, 100);
            const int64_t now = monotonicUs();
            switch (st) {
                case hal::CaptureStatus::Ok: {
                    lastFrameUs = now;
                    if (frame->corrupt) {
                        // A damaged buffer is dropped, never tracked or shown.
                        if (counters_.corrupt.fetch_add(1) == corruptLogged)
                            log(LogLevel::Warn, "camera: dropped damaged frame %llu",
                                static_cast<unsigned long long>(frame->sequence));
                        corruptLogged = counters_.corrupt.load();
                        continue;
                    }
                    counters_.captured.fetch_add(1, std::memory_order_relaxed);
                    captureRing_.back().frame = std::move(frame);
                    if (!captureRing_.publish()) counters_.dropped.fetch_add(1);
                    captureRing_.back().frame.reset();  // a dropped frame goes back at once
                    break;
                }
                case hal::CaptureStatus::Timeout:
                    if (now - lastFrameUs > config_.camera.timeoutMs * 1000LL) {
                        counters_.stalls.fetch_add(1);
                        log(LogLevel::Warn, "camera %s: no frame for %lld ms, restarting",
                            config_.camera.uri.c_str(),
                            static_cast<long long>((now - lastFrameUs) / 1000));
                        restartCamera("stall");
                        lastFrameUs = monotonicUs();
                    }
                    break;
                case hal::CaptureStatus::Disconnected:
                    log(LogLevel::Warn, "%s; waiting for it to come back", camera_->error().c_str());
                    notifier_.status("camera disconnected");
                    reconnectCamera();
                    lastFrameUs = monotonicUs();
                    break;
                case hal::CaptureStatus::EndOfStream:
                    log(LogLevel::Info, "camera %s: end of clip", config_.camera.uri.c_str());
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
        }
    }

    void reconnectCamera() {
        camera_->stop();
        std::string lastError;
        while (!stop_) {
            std::this_thread::sleep_for(std::chrono::milliseconds(config_.camera.restartDelayMs));
            if (stop_) return;
            Status s = camera_->start();
            if (s) {
                counters_.reconnects.fetch_add(1);
                log(LogLevel::Info, "camera %s: back", config_.camera.uri.c_str());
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
        for (;;) {
            if (!captureRing_.waitConsume(50)) {
                if (stop_) break;
                if (captureEnd_ == CaptureEnd::Running) continue;
                if (!captureRing_.consume()) break;  // drained: the camera has ended
            }
            FrameRef frame = std::move(captureRing_.front().frame);
            if (reinitRequested_.exchange(false)) tracker_->requestReinit();
            const int64_t t0 = monotonicUs();
            const vision::YuvView yuv = adapter.adapt(*frame);
            const vision::TrackResult& result = tracker_->process(yuv, frame->sequence);
            counters_.track.add(monotonicUs() - t0);
            reportFace(result);
            if (auto s = csv_.write(result); !s) {
                log(LogLevel::Error, "%s", s.error().c_str());
                fatal_ = true;
                break;
            }
            if (display_->drawable()) {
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
        if (tracking && !tracking_)
            log(LogLevel::Info, "tracker: tracking the face at %d,%d %dx%d (score %.2f)",
                r.face.x, r.face.y, r.face.w, r.face.h, static_cast<double>(r.confidence));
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
        // GL objects live in this scope and are deleted while the context is current.
        drawFrames(started);
        display_->stop();
        renderDone_ = true;
    }

    void drawFrames(std::promise<Status>& started) {
        render::CameraQuad quad;
        if (auto s = quad.initGl(); !s) {
            started.set_value(s);
            return;
        }
        if (avatar_)
            if (auto s = avatar_->initGl(); !s) {
                started.set_value(s);
                return;
            }
        started.set_value(Status{});
        FrameAdapter adapter;
        // On a display with vsync the avatar keeps moving (breathing, blinking) between
        // camera frames; a headless display draws once per tracked frame.
        const bool redrawIdle = avatar_ && display_->vsync();
        vision::TrackResult last;
        int imageW = 0, imageH = 0;
        int64_t captureUs = 0;
        for (;;) {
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
                captureUs = in.frame->timestampUs;
                imageW = in.frame->width;
                imageH = in.frame->height;
                last = in.result;
                in.frame.reset();  // uploaded: the camera may have its buffer back
            }
            drawScene(quad, last, imageW, imageH, t0);
            const int64_t t1 = monotonicUs();
            counters_.draw.add(t1 - t0);
            if (auto s = display_->present(); !s) {
                log(LogLevel::Error, "%s", s.error().c_str());
                fatal_ = true;
                break;
            }
            const int64_t t2 = monotonicUs();
            counters_.present.add(t2 - t1);
            if (fresh) {
                counters_.latency.add(t2 - captureUs);
                counters_.rendered.fetch_add(1);
            }
        }
        if (avatar_) avatar_->releaseGl();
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
            const double scale = std::min(static_cast<double>(w) / imageW,
                                          static_cast<double>(h) / imageH);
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
        if (config_.display.inset) {
            const int iw = static_cast<int>(w * config_.display.insetScale);
            const int ih = iw * imageH / imageW;
            const int margin = std::max(4, w / 80);
            quad.draw(w - iw - margin, margin, iw, ih, /*mirror=*/true);
        }
    }

    const Config& config_;
    const RunLimits& limits_;
    const std::atomic<bool>& externalStop_;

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

int runMirror(const Config& config, const RunLimits& limits, const std::atomic<bool>& stop) {
    Pipeline pipeline(config, limits, stop);
    return pipeline.run();
}

}  // namespace am::app
