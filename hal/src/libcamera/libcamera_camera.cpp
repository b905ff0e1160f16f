// libcamera camera (the Raspberry Pi camera stack): one CameraManager for the process,
// a camera picked by id or the first, one YUV420 (or NV12) stream at the configured size
// and frame rate, a request per buffer.
//
// Zero copy: each FrameBuffer's dma-buf planes are mapped once, and each buffer is a Frame
// slot owned by this camera. requestCompleted (libcamera's thread) pushes the request into
// a small queue that capture() waits on; CPU access to a delivered frame is bracketed by
// DMA_BUF_IOCTL_SYNC (start on delivery, end on release); recycle() (the last FrameRef
// dropped, any thread) re-queues the request. Frames still held at stop() stay mapped
// until released. The camera's disconnected signal becomes CaptureStatus::Disconnected.
//
// Builds against Debian 12's libcamera 0.0.3 and newer: StreamRoles is never named (a
// std::vector converts to both the old vector and the new Span parameter), and the
// transform/orientation change (0.2) is guarded on <libcamera/version.h>.
#include <fcntl.h>
#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/controls.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/logging.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>
#include <libcamera/version.h>
#include <linux/dma-buf.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>
#if LIBCAMERA_VERSION_MAJOR > 0 || LIBCAMERA_VERSION_MINOR >= 2
#define AM_LIBCAMERA_ORIENTATION 1
#include <libcamera/orientation.h>
#else
#include <libcamera/transform.h>
#endif

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "backends.h"
#include "core/clock.h"
#include "core/handles.h"
#include "frame_layout.h"

namespace am::hal {
namespace lc = libcamera;
namespace {

// libcamera aborts when two CameraManagers exist at once: every camera of the process
// shares this one, and a new one is made only after the last user has let go.
std::mutex gManagerMutex;
std::weak_ptr<lc::CameraManager> gManager;

Result<std::shared_ptr<lc::CameraManager>> sharedCameraManager() {
    std::lock_guard lock(gManagerMutex);
    if (auto cm = gManager.lock()) return cm;
    // libcamera's INFO lines (its version, every start) are noise in the firmware's log;
    // LIBCAMERA_LOG_LEVELS set by the user still wins.
    setenv("LIBCAMERA_LOG_LEVELS", "*:WARN", 0);
    lc::logSetLevel("*", "WARN");
    auto started = std::make_unique<lc::CameraManager>();
    if (const int rc = started->start(); rc < 0)
        return fail("cannot start libcamera: " + errnoText(-rc));
    std::shared_ptr<lc::CameraManager> cm(started.release(), [](lc::CameraManager* m) {
        std::lock_guard inner(gManagerMutex);  // no new manager until this one is gone
        m->stop();
        delete m;
    });
    gManager = cm;
    return cm;
}

enum class FormatChoice { Auto, Yuv420, Nv12, Rgb };

struct Options {
    std::string id;  // empty: the first camera
    FormatChoice format = FormatChoice::Auto;
    bool rotate180 = false;
    bool hflip = false;
};

class LibcameraCamera final : public Camera, public FrameOwner {
public:
    LibcameraCamera(std::string uriText, Options options, const CameraConfig& config)
        : uriText_(std::move(uriText)), options_(std::move(options)), config_(config) {}
    ~LibcameraCamera() override;

    Status start() override;
    void stop() override;
    CaptureStatus capture(FrameRef& frame, int timeoutMs) override;
    CameraInfo info() const override {
        std::lock_guard lock(mutex_);
        return info_;
    }
    std::string error() const override {
        std::lock_guard lock(mutex_);
        return error_;
    }
    void recycle(Frame& frame) override;

private:
    struct DmaBufMap {
        int fd = -1;  // borrowed from the FrameBuffer (dma-buf)
        Mapping map;
    };
    struct Slot {
        Frame frame;
        lc::Request* request = nullptr;
        std::array<DmaBufMap, 3> maps{};  // unmapped with the slot
        int mapCount = 0;
        void sync(uint64_t flags) const {
            for (int i = 0; i < mapCount; ++i) {
                dma_buf_sync s{flags};
                ::ioctl(maps[i].fd, DMA_BUF_IOCTL_SYNC, &s);
            }
        }
    };
    // One streaming session's buffers; outlives stop() while frames are held.
    struct Session {
        std::vector<std::unique_ptr<Slot>> slots;
        int outstanding = 0;
        bool live = false;
    };

    Error failure(const std::string& what) const {
        return fail("camera " + uriText_ + ": " + what);
    }
    Status configure();
    Status mapBuffers(lc::Stream* stream, const lc::StreamConfiguration& sc, PixelFormat format);
    void requestComplete(lc::Request* request);
    void onDisconnected();
    void teardown();

    const std::string uriText_;
    const Options options_;
    const CameraConfig config_;

    std::shared_ptr<lc::CameraManager> manager_;  // kept across stop()/start()
    std::shared_ptr<lc::Camera> camera_;
    std::unique_ptr<lc::CameraConfiguration> cameraConfig_;
    std::unique_ptr<lc::FrameBufferAllocator> allocator_;
    std::vector<std::unique_ptr<lc::Request>> requests_;
    lc::Stream* stream_ = nullptr;
    bool acquired_ = false;
    bool started_ = false;

    mutable std::mutex mutex_;
    std::condition_variable completed_;
    std::unique_ptr<Session> session_;
    std::vector<std::unique_ptr<Session>> retired_;
    std::array<lc::Request*, 16> queue_{};  // completed, not yet captured
    int queueHead_ = 0;
    int queueCount_ = 0;
    bool disconnected_ = false;
    std::string error_;
    CameraInfo info_;
};

LibcameraCamera::~LibcameraCamera() {
    stop();
    std::unique_lock lock(mutex_);
    completed_.wait_for(lock, std::chrono::seconds(1), [&] {
        for (const auto& s : retired_)
            if (s->outstanding > 0) return false;
        return true;
    });
    retired_.clear();
}

Status LibcameraCamera::start() {
    if (started_) return {};
    if (!manager_) {
        auto cm = sharedCameraManager();
        if (!cm) return failure(cm.error());
        manager_ = std::move(*cm);
    }
    const auto cameras = manager_->cameras();
    if (cameras.empty())
        return failure(
            "no camera found (is it connected and enabled? the user needs group "
            "'video')");
    if (options_.id.empty()) {
        camera_ = cameras.front();
    } else {
        camera_ = manager_->get(options_.id);
        if (!camera_) {
            std::string list;
            for (const auto& c : cameras) list += (list.empty() ? "" : ", ") + c->id();
            return failure("no camera '" + options_.id + "' (cameras: " + list + ")");
        }
    }
    if (const int rc = camera_->acquire(); rc < 0) {
        const std::string id = camera_->id();
        camera_.reset();
        return failure("cannot acquire camera '" + id +
                       "': " + (rc == -EBUSY ? "it is in use by another process" : errnoText(-rc)));
    }
    acquired_ = true;
    if (Status st = configure(); !st) {
        teardown();
        return st;
    }
    return {};
}

Status LibcameraCamera::configure() {
    const std::string id = camera_->id();
    cameraConfig_ =
        camera_->generateConfiguration(std::vector<lc::StreamRole>{lc::StreamRole::VideoRecording});
    if (!cameraConfig_ || cameraConfig_->empty())
        return failure("camera '" + id + "' offers no video stream");

#ifdef AM_LIBCAMERA_ORIENTATION
    if (options_.rotate180 && options_.hflip)
        cameraConfig_->orientation = lc::Orientation::Rotate180Mirror;
    else if (options_.rotate180)
        cameraConfig_->orientation = lc::Orientation::Rotate180;
    else if (options_.hflip)
        cameraConfig_->orientation = lc::Orientation::Rotate0Mirror;
#else
    lc::Transform transform = lc::Transform::Identity;
    if (options_.rotate180) transform = transform * lc::Transform::Rot180;
    if (options_.hflip) transform = transform * lc::Transform::HFlip;
    cameraConfig_->transform = transform;
#endif

    lc::StreamConfiguration& sc = cameraConfig_->at(0);
    // YUV 4:2:0 first (the tracker reads its luma in place); packed RGB only from a camera
    // with no ISP that offers nothing else (vimc, a raw sensor pipeline): the tracker's
    // adapter converts it once per frame.
    std::vector<lc::PixelFormat> wanted;
    const auto want = [&](FormatChoice choice, const lc::PixelFormat& f) {
        if (options_.format == FormatChoice::Auto || options_.format == choice) wanted.push_back(f);
    };
    want(FormatChoice::Yuv420, lc::formats::YUV420);
    want(FormatChoice::Nv12, lc::formats::NV12);
    want(FormatChoice::Rgb, lc::formats::BGR888);  // DRM order: R, G, B in memory
    bool ok = false;
    std::string got;
    for (const lc::PixelFormat& f : wanted) {
        sc.pixelFormat = f;
        sc.size =
            lc::Size(static_cast<unsigned>(config_.width), static_cast<unsigned>(config_.height));
        sc.bufferCount = static_cast<unsigned>(std::max(2, config_.bufferCount));
        const auto status = cameraConfig_->validate();
        got = sc.pixelFormat.toString();
        if (status != lc::CameraConfiguration::Invalid && sc.pixelFormat == f) {
            ok = true;
            break;
        }
    }
    if (!ok)
        return failure("camera '" + id + "' offers no YUV420, NV12 or BGR888 stream (it offers " +
                       got + ")");
    const PixelFormat format = sc.pixelFormat == lc::formats::YUV420 ? PixelFormat::I420
                               : sc.pixelFormat == lc::formats::NV12 ? PixelFormat::NV12
                                                                     : PixelFormat::RGB24;

    if (const int rc = camera_->configure(cameraConfig_.get()); rc < 0)
        return failure("cannot configure camera '" + id + "': " + errnoText(-rc));
    stream_ = sc.stream();
    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (allocator_->allocate(stream_) < 0)
        return failure("cannot allocate buffers for camera '" + id + "'");
    if (Status st = mapBuffers(stream_, sc, format); !st) return st;

    camera_->requestCompleted.connect(this, &LibcameraCamera::requestComplete);
    camera_->disconnected.connect(this, &LibcameraCamera::onDisconnected);

    lc::ControlList controls(camera_->controls());
    const auto& supported = camera_->controls();
    if (config_.fps > 0 &&
        supported.find(lc::controls::FrameDurationLimits.id()) != supported.end()) {
        const int64_t frameUs = 1000000 / config_.fps;
        controls.set(lc::controls::FrameDurationLimits,
                     lc::Span<const int64_t, 2>({frameUs, frameUs}));
    }
    {
        std::lock_guard lock(mutex_);
        disconnected_ = false;
        queueHead_ = queueCount_ = 0;
        session_->live = true;
        error_.clear();
        info_.name = id;
        info_.width = static_cast<int>(sc.size.width);
        info_.height = static_cast<int>(sc.size.height);
        info_.fps = config_.fps;
        info_.format = format;
    }
    if (const int rc = camera_->start(&controls); rc < 0)
        return failure("cannot start camera '" + id + "': " + errnoText(-rc));
    started_ = true;
    std::lock_guard lock(mutex_);
    for (auto& request : requests_) {
        if (const int rc = camera_->queueRequest(request.get()); rc < 0)
            return failure("cannot queue a request to camera '" + id + "': " + errnoText(-rc));
    }
    return {};
}

Status LibcameraCamera::mapBuffers(lc::Stream* stream, const lc::StreamConfiguration& sc,
                                   PixelFormat format) {
    auto session = std::make_unique<Session>();
    const auto& buffers = allocator_->buffers(stream);
    for (size_t i = 0; i < buffers.size(); ++i) {
        lc::FrameBuffer* buffer = buffers[i].get();
        auto slot = std::make_unique<Slot>();
        slot->frame.setOwner(this);
        std::array<PlaneSpan, 3> spans{};
        const auto& planes = buffer->planes();
        const int planeCount = static_cast<int>(std::min<size_t>(planes.size(), 3));
        for (int p = 0; p < planeCount; ++p) {
            const int fd = planes[p].fd.get();
            const Mapping* map = nullptr;
            for (int m = 0; m < slot->mapCount; ++m)
                if (slot->maps[m].fd == fd) map = &slot->maps[m].map;
            if (!map) {
                // The whole dma-buf: its size is what lseek to the end says.
                const off_t end = ::lseek(fd, 0, SEEK_END);
                size_t length = end > 0 ? static_cast<size_t>(end) : 0;
                for (int q = 0; q < planeCount; ++q)
                    if (planes[q].fd.get() == fd)
                        length = std::max<size_t>(length, planes[q].offset + planes[q].length);
                Mapping mapped(length, PROT_READ, MAP_SHARED, fd);
                if (!mapped.isValid())
                    return failure("cannot map camera buffers: " + errnoText(errno));
                DmaBufMap& added = slot->maps[slot->mapCount++];
                added.fd = fd;
                added.map = std::move(mapped);
                map = &added.map;
            }
            spans[p] = {map->data() + planes[p].offset, planes[p].length};
        }
        if (!layoutCameraFrame(slot->frame, format, static_cast<int>(sc.size.width),
                               static_cast<int>(sc.size.height), sc.stride, spans.data(),
                               planeCount))
            return failure("camera buffer planes do not fit a " + sc.toString() + " image");
        std::unique_ptr<lc::Request> request = camera_->createRequest(i);
        if (!request || request->addBuffer(stream, buffer) < 0)
            return failure("cannot create capture requests");
        slot->request = request.get();
        requests_.push_back(std::move(request));
        session->slots.push_back(std::move(slot));
    }
    std::lock_guard lock(mutex_);
    session_ = std::move(session);
    return {};
}

void LibcameraCamera::requestComplete(lc::Request* request) {
    if (request->status() == lc::Request::RequestCancelled) return;  // stop() in progress
    {
        std::lock_guard lock(mutex_);
        if (!session_ || !session_->live) return;
        if (queueCount_ == static_cast<int>(queue_.size())) {
            // Nobody is capturing: recycle the oldest at once (it was never handed out).
            lc::Request* oldest = queue_[queueHead_];
            queueHead_ = (queueHead_ + 1) % static_cast<int>(queue_.size());
            --queueCount_;
            oldest->reuse(lc::Request::ReuseBuffers);
            camera_->queueRequest(oldest);
        }
        queue_[(queueHead_ + queueCount_) % static_cast<int>(queue_.size())] = request;
        ++queueCount_;
    }
    completed_.notify_all();
}

void LibcameraCamera::onDisconnected() {
    {
        std::lock_guard lock(mutex_);
        disconnected_ = true;
        error_ = "camera " + uriText_ + ": camera '" + info_.name + "' was disconnected";
    }
    completed_.notify_all();
}

CaptureStatus LibcameraCamera::capture(FrameRef& out, int timeoutMs) {
    std::unique_lock lock(mutex_);
    if (!session_ || !session_->live) {
        error_ = "camera " + uriText_ + ": not started";
        return CaptureStatus::Error;
    }
    completed_.wait_for(lock, std::chrono::milliseconds(timeoutMs),
                        [&] { return queueCount_ > 0 || disconnected_; });
    if (disconnected_) return CaptureStatus::Disconnected;
    if (queueCount_ == 0)  // with every buffer held downstream no request is queued to fill
        return session_->outstanding >= static_cast<int>(session_->slots.size())
                   ? CaptureStatus::Starved
                   : CaptureStatus::Timeout;
    lc::Request* request = queue_[queueHead_];
    queueHead_ = (queueHead_ + 1) % static_cast<int>(queue_.size());
    --queueCount_;

    Slot& slot = *session_->slots.at(static_cast<size_t>(request->cookie()));
    const lc::FrameMetadata& meta = request->buffers().begin()->second->metadata();
    slot.frame.sequence = meta.sequence;
    slot.frame.timestampUs =
        meta.timestamp ? static_cast<int64_t>(meta.timestamp / 1000) : monotonicUs();
    slot.frame.corrupt = meta.status != lc::FrameMetadata::FrameSuccess;
    slot.sync(DMA_BUF_SYNC_START | DMA_BUF_SYNC_READ);
    ++session_->outstanding;
    lock.unlock();
    out = FrameRef(&slot.frame);  // may recycle the caller's previous frame: no lock held
    return CaptureStatus::Ok;
}

void LibcameraCamera::recycle(Frame& frame) {
    std::lock_guard lock(mutex_);
    const auto find = [&](Session& s) -> Slot* {
        for (auto& slot : s.slots)
            if (&slot->frame == &frame) return slot.get();
        return nullptr;
    };
    if (session_) {
        if (Slot* slot = find(*session_)) {
            slot->sync(DMA_BUF_SYNC_END | DMA_BUF_SYNC_READ);
            --session_->outstanding;
            if (session_->live && !disconnected_) {
                slot->request->reuse(lc::Request::ReuseBuffers);
                camera_->queueRequest(slot->request);  // queued to libcamera's thread
            }
            return;
        }
    }
    for (auto it = retired_.begin(); it != retired_.end(); ++it) {
        if (Slot* slot = find(**it)) {
            slot->sync(DMA_BUF_SYNC_END | DMA_BUF_SYNC_READ);
            if (--(*it)->outstanding == 0) {
                retired_.erase(it);  // unmaps
                completed_.notify_all();
            }
            return;
        }
    }
}

void LibcameraCamera::teardown() {
    if (started_) {
        {
            std::lock_guard lock(mutex_);
            if (session_) session_->live = false;
        }
        camera_->stop();  // completes pending requests as cancelled, on libcamera's thread
        started_ = false;
    }
    if (camera_) {
        camera_->requestCompleted.disconnect(this);
        camera_->disconnected.disconnect(this);
    }
    {
        std::lock_guard lock(mutex_);
        queueHead_ = queueCount_ = 0;
        if (session_) {
            for (auto& slot : session_->slots) slot->request = nullptr;
            if (session_->outstanding > 0) retired_.push_back(std::move(session_));
            session_.reset();
        }
    }
    requests_.clear();
    if (allocator_ && stream_) allocator_->free(stream_);
    allocator_.reset();  // the dma-bufs of held frames live on through their mappings
    stream_ = nullptr;
    cameraConfig_.reset();
    if (camera_ && acquired_) camera_->release();
    acquired_ = false;
    camera_.reset();
}

void LibcameraCamera::stop() {
    teardown();
}

Result<Options> parseOptions(const Uri& uri) {
    if (Status st = uri.onlyParams({"format", "rotation", "hflip"}); !st)
        return Error{"camera: " + st.error()};
    Options o;
    o.id = uri.path;
    if (auto it = uri.params.find("format"); it != uri.params.end()) {
        if (it->second == "auto")
            o.format = FormatChoice::Auto;
        else if (it->second == "yuv420" || it->second == "i420")
            o.format = FormatChoice::Yuv420;
        else if (it->second == "nv12")
            o.format = FormatChoice::Nv12;
        else if (it->second == "rgb")
            o.format = FormatChoice::Rgb;
        else
            return fail("camera " + uri.text + ": format='" + it->second +
                        "' is not one of auto, yuv420, nv12, rgb");
    }
    auto rotation = uri.intParam("rotation", 0, 0, 180);
    if (!rotation) return Error{"camera: " + rotation.error()};
    if (*rotation != 0 && *rotation != 180)
        return fail("camera " + uri.text + ": rotation must be 0 or 180");
    o.rotate180 = *rotation == 180;
    auto hflip = uri.boolParam("hflip", false);
    if (!hflip) return Error{"camera: " + hflip.error()};
    o.hflip = *hflip;
    return o;
}

}  // namespace

Result<std::unique_ptr<Camera>> openLibcameraCamera(const Uri& uri, const CameraConfig& config) {
    auto options = parseOptions(uri);
    if (!options) return Error{options.error()};
    return std::unique_ptr<Camera>(
        std::make_unique<LibcameraCamera>(uri.text, std::move(*options), config));
}

}  // namespace am::hal
