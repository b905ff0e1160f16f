// The file camera: a recorded clip played as if it were a live camera, with the faults
// a real one has (stall, disconnect and reconnect, a damaged frame) on request.
//
//   file:PATH[?pace=realtime|consumer&loop=0|1&fps=N&stall_at=F&stall_ms=MS
//              &disconnect_at=F&reconnect_ms=MS&corrupt_at=F]
//
// pace=realtime (default) delivers at the clip's frame rate; pace=consumer delivers the
// next frame only once every earlier one has been released, so that nothing is dropped
// and a run is repeatable (tests). Fault frame numbers count delivered frames from 0;
// each fault happens once.
#include <algorithm>
#include <mutex>
#include <thread>

#include "backends.h"
#include "core/clock.h"
#include "file/clip_reader.h"
#include "hal/frame_pool.h"

namespace am::hal {
namespace {

class FileCamera final : public Camera {
public:
    struct Faults {
        long stallAt = -1, stallMs = 0;
        long disconnectAt = -1, reconnectMs = 0;
        long corruptAt = -1;
    };

    FileCamera(std::string uriText, std::string path, const CameraConfig& config, bool consumerPace,
               bool loop, double fpsOverride, Faults faults)
        : uri_(std::move(uriText)), path_(std::move(path)), config_(config),
          consumerPace_(consumerPace), loop_(loop), fpsOverride_(fpsOverride), faults_(faults) {}

    ~FileCamera() override { stop(); }

    Status start() override {
        if (disconnectedAtUs_ != 0) {
            const int64_t back = disconnectedAtUs_ + faults_.reconnectMs * 1000;
            if (monotonicUs() < back)
                return fail("camera " + uri_ + ": device not present (simulated disconnect)");
            disconnectedAtUs_ = 0;
        }
        if (!reader_) {
            auto reader = openClip(path_, fpsOverride_ > 0 ? fpsOverride_ : 30.0);
            if (!reader) return fail("camera " + uri_ + ": " + reader.error());
            reader_ = std::move(*reader);
            const ClipInfo& ci = reader_->info();
            // Pool slots: enough for the ring slots and the stages that hold frames.
            pool_.configure(PixelFormat::I420, ci.width, ci.height,
                            std::max(consumerPace_ ? 1 : 2, config_.bufferCount));
        }
        streaming_ = true;
        nextDueUs_ = monotonicUs();
        return {};
    }

    void stop() override { streaming_ = false; }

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
        if (disconnectedAtUs_ != 0 || !streaming_) {
            error_ = "camera " + uri_ + ": device disconnected";
            return disconnectedAtUs_ != 0 ? CaptureStatus::Disconnected : CaptureStatus::Error;
        }
        const int64_t now = monotonicUs();
        const int64_t deadline = now + int64_t{timeoutMs} * 1000;

        if (stallUntilUs_ != 0) {
            if (now < stallUntilUs_) {
                sleepUntil(std::min(deadline, stallUntilUs_));
                if (monotonicUs() < stallUntilUs_) return CaptureStatus::Timeout;
            }
            stallUntilUs_ = 0;
            nextDueUs_ = monotonicUs();
        }
        if (delivered_ == faults_.stallAt && !stalled_) {
            stalled_ = true;
            stallUntilUs_ = now + faults_.stallMs * 1000;
            return capture(out, timeoutMs);
        }
        if (delivered_ == faults_.disconnectAt && !disconnected_) {
            disconnected_ = true;
            disconnectedAtUs_ = now;
            streaming_ = false;
            error_ = "camera " + uri_ + ": device disconnected (simulated)";
            return CaptureStatus::Disconnected;
        }

        if (consumerPace_) {
            if (!pool_.waitAllFree(timeoutMs)) return CaptureStatus::Timeout;
        } else if (nextDueUs_ > now) {
            if (nextDueUs_ > deadline) {
                sleepUntil(deadline);
                return CaptureStatus::Timeout;
            }
            sleepUntil(nextDueUs_);
        }

        FrameRef frame = pool_.acquire(std::max<int64_t>(0, (deadline - monotonicUs()) / 1000));
        if (!frame) return CaptureStatus::Timeout;  // every buffer is held downstream

        ReadStatus rs = reader_->read(*frame);
        if (rs == ReadStatus::End && loop_ && delivered_ > 0) {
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
        if (delivered_ == faults_.corruptAt) damage(*frame);
        frame->sequence = delivered_++;
        frame->timestampUs = monotonicUs();
        nextDueUs_ = std::max(nextDueUs_, frame->timestampUs - 1000000) +
                     static_cast<int64_t>(1e6 / fps());
        out = std::move(frame);
        return CaptureStatus::Ok;
    }

private:
    double fps() const {
        if (fpsOverride_ > 0) return fpsOverride_;
        return reader_ && reader_->info().fps > 0 ? reader_->info().fps : 30.0;
    }

    // What a damaged transfer looks like: the lower part of the image is stripes of
    // garbage, and the device says so.
    static void damage(Frame& frame) {
        frame.corrupt = true;
        const Plane& y = frame.planes[0];
        for (int row = frame.height / 2; row < frame.height; ++row)
            for (int x = 0; x < frame.width; ++x)
                y.data[row * y.stride + x] = static_cast<uint8_t>((x * 37 + row * 101) & 0xff);
    }

    static void sleepUntil(int64_t us) {
        const int64_t now = monotonicUs();
        if (us > now) std::this_thread::sleep_for(std::chrono::microseconds(us - now));
    }

    std::string uri_;
    std::string path_;
    CameraConfig config_;
    bool consumerPace_;
    bool loop_;
    double fpsOverride_;
    Faults faults_;

    std::unique_ptr<ClipReader> reader_;
    FramePool pool_;
    bool streaming_ = false;
    long delivered_ = 0;
    int64_t nextDueUs_ = 0;
    bool stalled_ = false;
    int64_t stallUntilUs_ = 0;
    bool disconnected_ = false;
    int64_t disconnectedAtUs_ = 0;
    std::string error_;
};

}  // namespace

Result<std::unique_ptr<Camera>> openFileCamera(const Uri& uri, const CameraConfig& config) {
    if (uri.path.empty()) return fail("camera '" + uri.text + "': missing path (file:PATH)");
    if (auto s = uri.onlyParams({"pace", "loop", "fps", "stall_at", "stall_ms", "disconnect_at",
                                 "reconnect_ms", "corrupt_at"});
        !s)
        return fail("camera " + s.error());
    bool consumer = false;
    if (auto it = uri.params.find("pace"); it != uri.params.end()) {
        if (it->second == "consumer")
            consumer = true;
        else if (it->second != "realtime")
            return fail("camera '" + uri.text + "': pace='" + it->second +
                        "' is not realtime or consumer");
    }
    auto loop = uri.boolParam("loop", false);
    auto fps = uri.intParam("fps", 0, 1, 240);
    auto stallAt = uri.intParam("stall_at", -1, 0, 1L << 40);
    auto stallMs = uri.intParam("stall_ms", 2000, 0, 600000);
    auto disconnectAt = uri.intParam("disconnect_at", -1, 0, 1L << 40);
    auto reconnectMs = uri.intParam("reconnect_ms", 1000, 0, 600000);
    auto corruptAt = uri.intParam("corrupt_at", -1, 0, 1L << 40);
    for (const std::string* e : {&loop.error(), &fps.error(), &stallAt.error(), &stallMs.error(),
                                 &disconnectAt.error(), &reconnectMs.error(), &corruptAt.error()})
        if (!e->empty()) return fail("camera " + *e);
    FileCamera::Faults faults{*stallAt, *stallMs, *disconnectAt, *reconnectMs, *corruptAt};
    return std::unique_ptr<Camera>(std::make_unique<FileCamera>(
        uri.text, uri.path, config, consumer, *loop, static_cast<double>(*fps), faults));
}

}  // namespace am::hal
