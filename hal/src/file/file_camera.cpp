// The file camera: a recorded clip played as if it were a live camera, with the faults
// a real one has (stall, disconnect and reconnect, a damaged frame) on request.
//
//   file:PATH[?pace=realtime|consumer&loop=0|1&fps=N&stall_at=F&stall_ms=MS
//              &disconnect_at=F&reconnect_ms=MS&corrupt_at=F&corrupt_count=N]
//
// pace=realtime (default) delivers at the clip's frame rate; pace=consumer delivers the
// next frame only once every earlier one has been released, so that nothing is dropped
// and a run is repeatable (tests). Fault frame numbers count delivered frames from 0;
// each fault happens once.
#include "backends.h"
#include "file/clip_reader.h"
#include "hal/frame_pool.h"
#include "sim_timeline.h"

namespace am::hal {
namespace {

class FileCamera final : public Camera {
public:
    FileCamera(std::string uriText, std::string path, const CameraConfig& config, bool consumerPace,
               bool loop, double fpsOverride, SimFaults faults)
        : uri_(std::move(uriText)), path_(std::move(path)), config_(config), loop_(loop),
          fpsOverride_(fpsOverride), timeline_(uri_, consumerPace, faults) {}

    ~FileCamera() override { stop(); }

    Status start() override {
        if (auto s = timeline_.reconnect(); !s) return s;
        if (!reader_) {
            auto reader = openClip(path_, fpsOverride_ > 0 ? fpsOverride_ : 30.0);
            if (!reader) return fail("camera " + uri_ + ": " + reader.error());
            reader_ = std::move(*reader);
            const ClipInfo& ci = reader_->info();
            // Pool slots: enough for the ring slots and the stages that hold frames.
            pool_.configure(PixelFormat::I420, ci.width, ci.height,
                            timeline_.poolSlots(config_.bufferCount));
        }
        timeline_.start();
        return {};
    }

    void stop() override { timeline_.stop(); }

    CameraInfo info() const override {
        CameraInfo info;
        info.name = path_;
        info.format = PixelFormat::I420;
        if (reader_) {
            info.width = reader_->info().width;
            info.height = reader_->info().height;
            info.fps = fps();
            info.frameCount = reader_->info().frameCount;
        }
        return info;
    }

    std::string error() const override { return error_; }

    CaptureStatus capture(FrameRef& out, int timeoutMs) override {
        out.reset();
        FrameRef frame;
        const CaptureStatus status = timeline_.next(pool_, timeoutMs, false, frame, error_);
        if (status != CaptureStatus::Ok) return status;

        ReadStatus rs = reader_->read(*frame);
        if (rs == ReadStatus::End && loop_ && timeline_.delivered() > 0) {
            if (auto s = reader_->rewind(); !s) {
                error_ = "camera " + uri_ + ": " + s.error();
                return CaptureStatus::Error;
            }
            rs = reader_->read(*frame);
        }
        if (rs == ReadStatus::End) return CaptureStatus::EndOfStream;
        if (rs == ReadStatus::Error) {
            error_ = "camera " + uri_ + ": " + reader_->error();
            return CaptureStatus::Error;
        }
        timeline_.deliver(*frame, fps());
        out = std::move(frame);
        return CaptureStatus::Ok;
    }

private:
    double fps() const {
        if (fpsOverride_ > 0) return fpsOverride_;
        return reader_ && reader_->info().fps > 0 ? reader_->info().fps : 30.0;
    }

    std::string uri_;
    std::string path_;
    CameraConfig config_;
    bool loop_;
    double fpsOverride_;
    SimTimeline timeline_;  // after uri_, which it copies

    std::unique_ptr<ClipReader> reader_;
    FramePool pool_;
    std::string error_;
};

}  // namespace

Result<std::unique_ptr<Camera>> openFileCamera(const Uri& uri, const CameraConfig& config) {
    if (uri.path.empty()) return fail("camera '" + uri.text + "': missing path (file:PATH)");
    if (auto s = uri.onlyParams({"pace", "loop", "fps", "stall_at", "stall_ms", "disconnect_at",
                                 "reconnect_ms", "corrupt_at", "corrupt_count"});
        !s)
        return fail("camera " + s.error());
    auto consumer = parseSimPace(uri, false);
    if (!consumer) return fail(consumer.error());
    auto loop = uri.boolParam("loop", false);
    auto fps = uri.intParam("fps", 0, 1, 240);
    for (const std::string* e : {&loop.error(), &fps.error()})
        if (!e->empty()) return fail("camera " + *e);
    auto faults = parseSimFaults(uri);
    if (!faults) return fail(faults.error());
    return std::unique_ptr<Camera>(std::make_unique<FileCamera>(
        uri.text, uri.path, config, *consumer, *loop, static_cast<double>(*fps), *faults));
}

}  // namespace am::hal
