// The synthetic camera: a face photo rendered as a textured 3D head (synthetic_head.h)
// following a scripted track (scenario.h), offscreen, with the exact truth written as CSV.
//
//   synthetic:SCENARIO.toml[?pace=consumer|realtime&loop=0|1&stall_at=F&stall_ms=MS
//                           &stall_drops=0|1&disconnect_at=F&reconnect_ms=MS&corrupt_at=F
//                           &corrupt_count=N&assets=DIR]
//
// pace=consumer (default here, unlike the file camera) renders the next frame only once
// every earlier one has been released, so a run is repeatable; realtime paces at the
// scenario's fps. Faults as the file camera's (frame numbers count delivered frames from 0,
// each happens once). assets= overrides where the canonical mesh is found (assets/avatar).
//
// GL: the camera has its own surfaceless EGL context, made on the first capture() and used
// from that thread only (the app's capture thread). Each frame is drawn into a 4x
// multisampled framebuffer, resolved, read back as RGBA and converted to I420 (libyuv) into
// a pooled frame. Per frame nothing is allocated (the truth row is formatted on the stack).
//
// Visitors (the scenario's [[visitor]] heads) are drawn after the first head, in the frames
// within their keys' span, over its picture and depth: the nearer head hides the farther.
//
// Truth (CameraConfig::truthCsv): one row per delivered frame in the --track-csv columns;
// `frame` is the frame's sequence number, t_us its scenario time; TRACK while the 17 feature
// points of a head are all in the picture and in front of the camera (with several such
// heads, the nearest: smallest tz), SEARCH (empty fields) otherwise.
#include <GLES3/gl3.h>
#include <libyuv.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "backends.h"
#include "core/handles.h"
#include "core/image_io.h"
#include "hal/frame_pool.h"
#include "headless/egl_context.h"
#include "sim_timeline.h"
#include "synthetic/scenario.h"
#include "synthetic/synthetic_head.h"

namespace am::hal {
namespace {

std::string defaultAssetsDir() {
    std::error_code ec;
    if (std::filesystem::exists(AM_INSTALL_ASSETS_DIR "/avatar/ibug68_to_mediapipe.csv", ec))
        return AM_INSTALL_ASSETS_DIR "/avatar";
    return AM_SOURCE_ASSETS_DIR "/avatar";
}

class SyntheticCamera final : public Camera {
public:
    SyntheticCamera(std::string uriText, Scenario scenario, const CameraConfig& config,
                    bool consumerPace, bool loop, SimFaults faults, std::string assetsDir)
        : uri_(std::move(uriText)),
          sc_(std::move(scenario)),
          config_(config),
          loop_(loop),
          assetsDir_(std::move(assetsDir)),
          timeline_(uri_, consumerPace, faults) {}

    ~SyntheticCamera() override {
        stop();
        // On another thread than the one that drew, the renderer's GL calls find no current
        // context and do nothing; its objects then die with the context.
        for (Head& h : heads_) h.renderer.reset();
        egl_.destroy();
    }

    Status start() override {
        if (auto s = timeline_.reconnect(); !s) return s;
        if (heads_.empty()) {
            std::vector<Head> heads(1 + sc_.visitors.size());
            for (size_t i = 0; i < heads.size(); ++i) {
                const std::string& texture = i == 0 ? sc_.texture : sc_.visitors[i - 1].texture;
                const std::string& landmarks =
                    i == 0 ? sc_.landmarks : sc_.visitors[i - 1].landmarks;
                const std::string what =
                    i == 0 ? sc_.path : sc_.path + ": visitor " + std::to_string(i);
                auto photo = loadRgb(texture);
                if (!photo)
                    return fail("camera " + uri_ + ": " + what + ": texture: " + photo.error());
                heads[i].photo = std::move(*photo);
                auto pts = loadPts(landmarks);
                if (!pts)
                    return fail("camera " + uri_ + ": " + what + ": landmarks: " + pts.error());
                auto head = SyntheticHead::build(assetsDir_, heads[i].photo, *pts);
                if (!head) return fail("camera " + uri_ + ": " + head.error());
                heads[i].head = std::make_unique<SyntheticHead>(std::move(*head));
            }
            heads_ = std::move(heads);
            pool_.configure(PixelFormat::I420, sc_.width, sc_.height,
                            timeline_.poolSlots(config_.bufferCount));
            rgba_.resize(static_cast<size_t>(sc_.width) * sc_.height * 4);
        }
        if (!config_.truthCsv.empty() && !truth_.isValid()) {
            truth_ = UniqueFile(config_.truthCsv.c_str(), "w");
            if (!truth_.isValid())
                return fail("truth csv " + config_.truthCsv +
                            ": cannot write: " + errnoText(errno));
            std::fprintf(truth_.get(), "%s\n", trackCsvHeader().c_str());
        }
        timeline_.start();
        return {};
    }

    void stop() override {
        timeline_.stop();
        if (truth_.isValid()) std::fflush(truth_.get());
    }

    CameraInfo info() const override {
        CameraInfo info;
        info.name = sc_.path;
        info.width = sc_.width;
        info.height = sc_.height;
        info.fps = sc_.fps;
        info.format = PixelFormat::I420;
        info.frameCount = loop_ ? -1 : sc_.frameCount();
        info.focalPx = sc_.focalPx;
        return info;
    }

    std::string error() const override { return error_; }

    CaptureStatus capture(FrameRef& out, int timeoutMs) override {
        out.reset();
        const long total = sc_.frameCount();
        const long n = timeline_.delivered();
        FrameRef frame;
        CaptureStatus status =
            timeline_.next(pool_, timeoutMs, !loop_ && n + dropped_ >= total, frame, error_);
        if (status == CaptureStatus::Ok) {
            // A stall with stall_drops=1: the scene went on meanwhile.
            dropped_ += timeline_.takeDropped(sc_.fps);
            if (!loop_ && n + dropped_ >= total) frame.reset(), status = CaptureStatus::EndOfStream;
        }
        if (status == CaptureStatus::EndOfStream && truth_.isValid()) std::fflush(truth_.get());
        if (status != CaptureStatus::Ok) return status;

        if (!gl_) {
            if (auto s = initGl(); !s) {
                error_ = "camera " + uri_ + ": " + s.error();
                return CaptureStatus::Error;
            }
        }
        const long index = (n + dropped_) % total;
        const double t = static_cast<double>(index) / sc_.fps;
        for (size_t i = 0; i < heads_.size(); ++i) {
            Head& h = heads_[i];
            h.present = i == 0 || sc_.visitors[i - 1].presentAt(t);
            if (!h.present) continue;
            const ScenarioState st = i == 0 ? sc_.at(t) : sc_.visitors[i - 1].at(t);
            h.pose = Pose::fromEuler({st.yawDeg, st.pitchDeg, st.rollDeg},
                                     Vec3(st.txMm, st.tyMm, st.tzMm));
            h.expression = {static_cast<float>(st.mouthOpen), static_cast<float>(st.smile),
                            static_cast<float>(st.browsUp), static_cast<float>(st.eyesClosed)};
            h.light = static_cast<float>(st.light);
        }
        if (auto s = renderFrame(*frame); !s) {
            error_ = "camera " + uri_ + ": " + s.error();
            return CaptureStatus::Error;
        }
        timeline_.deliver(*frame, sc_.fps);
        if (truth_.isValid())
            writeTruth(n, static_cast<int64_t>(
                              std::llround(static_cast<double>(n + dropped_) * 1e6 / sc_.fps)));
        out = std::move(frame);
        return CaptureStatus::Ok;
    }

private:
    Status initGl() {
        if (auto s = egl_.create(); !s) return s;
        const int w = sc_.width, h = sc_.height;
        glGenFramebuffers(2, fbo_);
        glGenRenderbuffers(3, rb_);
        GLint maxSamples = 0;
        glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
        const GLsizei samples = std::min<GLint>(4, maxSamples);
        glBindRenderbuffer(GL_RENDERBUFFER, rb_[0]);
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
        glBindRenderbuffer(GL_RENDERBUFFER, rb_[1]);
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_[0]);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_[0]);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_[1]);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return fail("multisampled framebuffer incomplete");
        glBindRenderbuffer(GL_RENDERBUFFER, rb_[2]);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_[1]);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_[2]);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return fail("resolve framebuffer incomplete");
        for (Head& head : heads_) {
            auto renderer = SyntheticHeadRenderer::create(*head.head, head.photo);
            if (!renderer) return Error{renderer.error()};
            head.renderer = std::move(*renderer);
        }
        gl_ = true;
        return {};
    }

    // Draws the heads present (their poses set) and converts the picture into `frame`.
    Status renderFrame(Frame& frame) {
        const int w = sc_.width, h = sc_.height;
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_[0]);
        for (size_t i = 0; i < heads_.size(); ++i) {
            const Head& head = heads_[i];
            if (!head.present) continue;
            SyntheticHeadRenderer::View view;
            view.pose = head.pose;
            view.expression = head.expression;
            view.light = head.light;
            view.focalPx = sc_.focalPx;
            view.width = w;
            view.height = h;
            view.backdrop = i == 0;
            if (auto s = head.renderer->draw(view); !s) return s;
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_[0]);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_[1]);
        glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_[1]);
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba_.data());
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        if (const GLenum e = glGetError(); e != GL_NO_ERROR)
            return fail("GL error 0x" + std::to_string(e) + " reading the frame back");
        // GL's rows run bottom-up: a negative height flips. Bytes R, G, B, A are libyuv's ABGR.
        const Plane* p = frame.planes.data();
        libyuv::ABGRToI420(rgba_.data() + static_cast<size_t>(h - 1) * w * 4, -w * 4, p[0].data,
                           static_cast<int>(p[0].stride), p[1].data, static_cast<int>(p[1].stride),
                           p[2].data, static_cast<int>(p[2].stride), w, h);
        frame.corrupt = false;
        return {};
    }

    void writeTruth(long frameNo, int64_t tUs) {
        // The nearest present head whose feature points are all in the picture.
        const Head* seen = nullptr;
        std::array<Eigen::Vector2d, kFeatureCount> pts{};
        for (const Head& head : heads_) {
            if (!head.present || (seen && head.pose.T.z() >= seen->pose.T.z())) continue;
            const auto p2 =
                head.head->project(head.pose, head.expression, sc_.focalPx, sc_.width, sc_.height);
            bool all = true;
            for (const auto& p : p2)
                all = all && std::isfinite(p.x()) && p.x() >= 0 && p.y() >= 0 &&
                      p.x() <= sc_.width - 1 && p.y() <= sc_.height - 1;
            if (all) seen = &head, pts = p2;
        }
        const bool inView = seen != nullptr;
        char row[2048];
        int n = std::snprintf(row, sizeof row, "%ld,%lld,%s", frameNo, static_cast<long long>(tUs),
                              inView ? "TRACK" : "SEARCH");
        if (inView) {
            const Pose& pose = seen->pose;
            const EulerDeg e = pose.euler();
            n += std::snprintf(row + n, sizeof row - n, ",%.3f,%.3f,%.3f,%.2f,%.2f,%.2f", e.yaw,
                               e.pitch, e.roll, pose.T.x(), pose.T.y(), pose.T.z());
            for (const auto& p : pts)
                n += std::snprintf(row + n, sizeof row - n, ",%.2f,%.2f", p.x(), p.y());
        } else {
            n += std::snprintf(row + n, sizeof row - n, ",,,,,,");
            for (int i = 0; i < kFeatureCount; ++i)
                n += std::snprintf(row + n, sizeof row - n, ",,");
        }
        row[n++] = '\n';
        // Flushed row by row, so that the file holds whole rows whenever the process ends.
        std::fwrite(row, 1, static_cast<size_t>(n), truth_.get());
        std::fflush(truth_.get());
    }

    std::string uri_;
    Scenario sc_;
    CameraConfig config_;
    bool loop_;
    std::string assetsDir_;
    SimTimeline timeline_;  // after uri_, which it copies
    long dropped_ = 0;      // scenario frames skipped by stalls (stall_drops=1)

    // The first head, then the visitors; each frame's pose of each one present.
    struct Head {
        RgbImage photo;
        std::unique_ptr<SyntheticHead> head;
        std::unique_ptr<SyntheticHeadRenderer> renderer;
        bool present = false;
        Pose pose;
        HeadExpression expression;
        float light = 1;
    };
    std::vector<Head> heads_;
    SurfacelessEgl egl_;
    bool gl_ = false;
    GLuint fbo_[2] = {0, 0};
    GLuint rb_[3] = {0, 0, 0};
    std::vector<uint8_t> rgba_;
    FramePool pool_;
    UniqueFile truth_;
    std::string error_;
};

}  // namespace

Result<std::unique_ptr<Camera>> openSyntheticCamera(const Uri& uri, const CameraConfig& config) {
    if (uri.path.empty())
        return fail("camera '" + uri.text + "': missing path (synthetic:SCENARIO.toml)");
    if (auto s = uri.onlyParams({"pace", "loop", "stall_at", "stall_ms", "stall_drops",
                                 "disconnect_at", "reconnect_ms", "corrupt_at", "corrupt_count",
                                 "faults_every", "assets"});
        !s)
        return fail("camera " + s.error());
    auto consumer = parseSimPace(uri, true);
    if (!consumer) return fail(consumer.error());
    auto loop = uri.boolParam("loop", false);
    if (!loop) return fail("camera " + loop.error());
    auto faults = parseSimFaults(uri);
    if (!faults) return fail(faults.error());
    auto scenario = loadScenario(uri.path);
    if (!scenario) return fail("camera " + uri.text + ": " + scenario.error());
    std::string assets = defaultAssetsDir();
    if (auto it = uri.params.find("assets"); it != uri.params.end()) assets = it->second;
    return std::unique_ptr<Camera>(std::make_unique<SyntheticCamera>(
        uri.text, std::move(*scenario), config, *consumer, *loop, *faults, std::move(assets)));
}

}  // namespace am::hal
