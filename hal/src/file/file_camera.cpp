// The file camera: a recorded clip played as if it were a live camera, with the faults
// a real one has (stall, disconnect and reconnect, a damaged frame) on request.
//
//   file:PATH[?pace=realtime|consumer&loop=0|1&fps=N&skip=N&stall_at=F&stall_ms=MS
//              &stall_drops=0|1&disconnect_at=F&reconnect_ms=MS&corrupt_at=F&corrupt_count=N]
//
// skip=N delivers every (N+1)-th frame of the clip at 1/(N+1) of its frame rate, as the
// camera of a board too busy to take every frame (or an exposure too long for the rate)
// does: the same scene, larger motion between frames.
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
               bool loop, double fpsOverride, int skip, SimFaults faults)
        : uri_(std::move(uriText)),
          path_(std::move(path)),
          config_(config),
          loop_(loop),
          fpsOverride_(fpsOverride),
          skip_(skip),
          timeline_(uri_, consumerPace, faults) {}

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
            const long clipFrames = reader_->info().frameCount;  // -1: not known
            info.frameCount = clipFrames < 0 ? -1 : (clipFrames + skip_) / (skip_ + 1);
        }
        return info;
    }

    std::string error() const override { return error_; }

    CaptureStatus capture(FrameRef& out, int timeoutMs) override {
        out.reset();
        FrameRef frame;
        const CaptureStatus status = timeline_.next(pool_, timeoutMs, false, frame, error_);
        if (status != CaptureStatus::Ok) return status;

        // The skipped frames (and those a stall_drops stall swallowed) are read into the
        // same buffer and overwritten.
        const long dropped = timeline_.takeDropped(fps());
        const long reads = (timeline_.delivered() > 0 ? skip_ + 1 : 1) + dropped * (skip_ + 1);
        ReadStatus rs = ReadStatus::Ok;
        for (long i = 0; i < reads && rs == ReadStatus::Ok; ++i) rs = readLooping(*frame);
        if (rs == ReadStatus::End && timeline_.delivered() == 0) {
            // A clip of a header alone (or an empty folder's worth) is no clip.
            error_ = "camera " + uri_ + ": " + path_ + ": no frames in the clip";
            return CaptureStatus::Error;
        }
        if (rs == ReadStatus::End) return CaptureStatus::EndOfStream;
        if (rs == ReadStatus::Error) return CaptureStatus::Error;
        timeline_.deliver(*frame, fps());
        out = std::move(frame);
        return CaptureStatus::Ok;
    }

private:
    // The next frame of the clip, from its start again at its end when looping; error_ says
    // what failed.
    ReadStatus readLooping(Frame& frame) {
        ReadStatus rs = reader_->read(frame);
        if (rs == ReadStatus::End && loop_ && timeline_.delivered() > 0) {
            if (auto s = reader_->rewind(); !s) {
                error_ = "camera " + uri_ + ": " + s.error();
                return ReadStatus::Error;
            }
            rs = reader_->read(frame);
        }
        if (rs == ReadStatus::Error) error_ = "camera " + uri_ + ": " + reader_->error();
        return rs;
    }

    double fps() const {
        double clip = 30.0;
        if (fpsOverride_ > 0)
            clip = fpsOverride_;
        else if (reader_ && reader_->info().fps > 0)
            clip = reader_->info().fps;
        return clip / (skip_ + 1);
    }

    std::string uri_;
    std::string path_;
    CameraConfig config_;
    bool loop_;
    double fpsOverride_;
    int skip_;
    SimTimeline timeline_;  // after uri_, which it copies

    std::unique_ptr<ClipReader> reader_;
    FramePool pool_;
    std::string error_;
};

}  // namespace

Result<std::unique_ptr<Camera>> openFileCamera(const Uri& uri, const CameraConfig& config) {
    if (uri.path.empty()) return fail("camera '" + uri.text + "': missing path (file:PATH)");
    if (auto s = uri.onlyParams({"pace", "loop", "fps", "skip", "stall_at", "stall_ms",
                                 "stall_drops", "disconnect_at", "reconnect_ms", "corrupt_at",
                                 "corrupt_count", "faults_every"});
        !s)
        return fail("camera " + s.error());
    auto consumer = parseSimPace(uri, false);
    if (!consumer) return fail(consumer.error());
    auto loop = uri.boolParam("loop", false);
    auto fps = uri.intParam("fps", 0, 1, 240);
    auto skip = uri.intParam("skip", 0, 0, 100);
    for (const std::string* e : {&loop.error(), &fps.error(), &skip.error()})
        if (!e->empty()) return fail("camera " + *e);
    auto faults = parseSimFaults(uri);
    if (!faults) return fail(faults.error());
    return std::unique_ptr<Camera>(std::make_unique<FileCamera>(
        uri.text, uri.path, config, *consumer, *loop, static_cast<double>(*fps), *skip, *faults));
}

}  // namespace am::hal
