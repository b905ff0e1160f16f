#include "v4l2_camera.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "backends.h"
#include "core/clock.h"
#ifdef AM_V4L2_MJPEG
#include "mjpeg_decoder.h"
#else
namespace am::hal {
class MjpegDecoder {};  // never made: MJPEG devices are refused in start()
}  // namespace am::hal
#endif

namespace am::hal {
namespace {

class SystemV4l2Io final : public V4l2Io {
public:
    int open(const char* path, int flags) override {
        const int fd = ::open(path, flags);
        return fd < 0 ? -errno : fd;
    }
    void close(int fd) override { ::close(fd); }
    int ioctl(int fd, unsigned long request, void* arg) override {
        int rc;
        do {
            rc = ::ioctl(fd, request, arg);
        } while (rc < 0 && errno == EINTR);
        return rc < 0 ? -errno : rc;
    }
    void* mmap(int fd, size_t length, off_t offset, int* error) override {
        void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset);
        if (p == MAP_FAILED) {
            *error = errno;
            return nullptr;
        }
        return p;
    }
    void munmap(void* address, size_t length) override { ::munmap(address, length); }
    int poll(int fd, short events, int timeoutMs, short* revents) override {
        pollfd p{fd, events, 0};
        const int rc = ::poll(&p, 1, timeoutMs);
        if (rc < 0) return -errno;
        *revents = p.revents;
        return rc;
    }
};

// Preference order among the formats we take: raw 4:2:0 first (the tracker reads luma in
// place), then packed 4:2:2, then MJPEG (costs a decode).
struct Candidate {
    uint32_t fourcc;
    V4l2FormatChoice choice;
    PixelFormat frameFormat;
};
constexpr Candidate kCandidates[] = {
    {V4L2_PIX_FMT_NV12, V4l2FormatChoice::Nv12, PixelFormat::NV12},
    {V4L2_PIX_FMT_YUV420, V4l2FormatChoice::I420, PixelFormat::I420},
    {V4L2_PIX_FMT_YUYV, V4l2FormatChoice::Yuyv, PixelFormat::YUYV},
    {V4L2_PIX_FMT_MJPEG, V4l2FormatChoice::Mjpeg, PixelFormat::I420},
    {V4L2_PIX_FMT_JPEG, V4l2FormatChoice::Mjpeg, PixelFormat::I420},
};

bool isJpeg(uint32_t fourcc) {
    return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG;
}

PixelFormat frameFormatOf(uint32_t fourcc) {
    for (const Candidate& c : kCandidates)
        if (c.fourcc == fourcc) return c.frameFormat;
    return PixelFormat::I420;
}

}  // namespace

V4l2Io& systemV4l2Io() {
    static SystemV4l2Io io;
    return io;
}

std::string fourccText(uint32_t fourcc) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) {
        const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
        s[i] = (c >= 32 && c < 127) ? c : '?';
    }
    return s;
}

V4l2Camera::V4l2Camera(std::string uriText, std::string path, const CameraConfig& config,
                       V4l2FormatChoice choice, V4l2Io& io)
    : uriText_(std::move(uriText)),
      path_(std::move(path)),
      config_(config),
      choice_(choice),
      io_(io) {
    info_.name = path_;
}

V4l2Camera::~V4l2Camera() {
    stop();
    std::unique_lock lock(mutex_);
    // Frames must be released before the camera goes; wait briefly as a last defence.
    returned_.wait_for(lock, std::chrono::seconds(1), [&] { return retired_.empty(); });
    for (auto& ring : retired_)
        for (auto& b : ring->buffers)
            if (b->memory) io_.munmap(b->memory, b->length);
    retired_.clear();
}

Error V4l2Camera::fail(const std::string& what) const {
    return am::fail("camera " + uriText_ + ": " + what);
}

Status V4l2Camera::start() {
    {
        std::lock_guard lock(mutex_);
        if (ring_) return {};
        collectRetired();
    }
    const int fd = io_.open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int e = -fd;
        std::string msg = "cannot open " + path_ + ": " + errnoText(e);
        if (e == EACCES || e == EPERM) msg += " (add the user to group 'video')";
        if (e == ENOENT) msg += " (is the camera plugged in? access needs group 'video')";
        return fail(msg);
    }
    auto ring = std::make_unique<Ring>();
    ring->fd = V4l2Fd(&io_, fd);

    v4l2_capability cap{};
    if (const int rc = io_.ioctl(fd, VIDIOC_QUERYCAP, &cap); rc < 0) {
        if (rc == -ENOTTY || rc == -EINVAL) return fail(path_ + " is not a V4L2 device");
        return fail("VIDIOC_QUERYCAP on " + path_ + ": " + errnoText(-rc));
    }
    const uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    const std::string card(reinterpret_cast<const char*>(cap.card),
                           strnlen(reinterpret_cast<const char*>(cap.card), sizeof cap.card));
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
        if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
            return fail(path_ + " ('" + card +
                        "') is a multi-planar capture device, which this backend does not "
                        "drive (use the libcamera backend)");
        return fail(path_ + " ('" + card + "') is not a video capture device");
    }
    if (!(caps & V4L2_CAP_STREAMING))
        return fail(path_ + " ('" + card + "') does not support streaming I/O");

    auto format = negotiate(fd);
    if (!format) return Error{format.error()};
#ifndef AM_V4L2_MJPEG
    if (isJpeg(format->fourcc))
        return fail(path_ +
                    " offers only MJPEG here, and MJPEG decoding was not built "
                    "(install libturbojpeg0-dev and reconfigure)");
#endif
    setFrameRate(fd);

    if (isJpeg(format->fourcc)) {
#ifdef AM_V4L2_MJPEG
        if (!decoder_) decoder_ = std::make_unique<MjpegDecoder>();
        if (!decoder_->isValid()) return fail("cannot create the JPEG decoder");
        decoder_->configure(format->width, format->height);
        if (pool_.capacity() != config_.bufferCount || info_.width != format->width ||
            info_.height != format->height) {
            if (pool_.outstanding() > 0)
                return fail(
                    "frames of the previous session are still held; release them "
                    "before restarting at a new size");
            pool_.configure(PixelFormat::I420, format->width, format->height, config_.bufferCount);
        }
#endif
    }
    if (Status st = allocate(*ring, *format); !st) {
        for (auto& b : ring->buffers)
            if (b->memory) io_.munmap(b->memory, b->length);
        return st;
    }

    std::lock_guard lock(mutex_);
    for (auto& b : ring->buffers) {
        if (const int rc = queue(*ring, *b); rc < 0) {
            const std::string msg = "VIDIOC_QBUF on " + path_ + ": " + errnoText(-rc);
            release(std::move(ring));
            return fail(msg);
        }
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (const int rc = io_.ioctl(fd, VIDIOC_STREAMON, &type); rc < 0) {
        const std::string msg = "VIDIOC_STREAMON on " + path_ + ": " + errnoText(-rc);
        release(std::move(ring));
        return fail(msg);
    }
    ring->live = true;
    ring_ = std::move(ring);
    fourcc_ = format->fourcc;
    info_.width = format->width;
    info_.height = format->height;
    info_.format = frameFormatOf(format->fourcc);
    error_.clear();
    return {};
}

double V4l2Camera::maxFps(int fd, uint32_t fourcc, int width, int height) {
    double best = -1;  // unknown: the driver does not enumerate intervals
    for (uint32_t i = 0; i < 64; ++i) {
        v4l2_frmivalenum iv{};
        iv.index = i;
        iv.pixel_format = fourcc;
        iv.width = static_cast<uint32_t>(width);
        iv.height = static_cast<uint32_t>(height);
        if (io_.ioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) < 0) break;
        const v4l2_fract f = iv.type == V4L2_FRMIVAL_TYPE_DISCRETE ? iv.discrete : iv.stepwise.min;
        if (f.numerator > 0) best = std::max(best, double(f.denominator) / f.numerator);
        if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;
    }
    return best;
}

Result<V4l2Camera::Negotiated> V4l2Camera::negotiate(int fd) {
    uint32_t offered[32];
    int offeredCount = 0;
    for (uint32_t i = 0; i < 32; ++i) {
        v4l2_fmtdesc desc{};
        desc.index = i;
        desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (io_.ioctl(fd, VIDIOC_ENUM_FMT, &desc) < 0) break;
        offered[offeredCount++] = desc.pixelformat;
    }
    const auto isOffered = [&](uint32_t fourcc) {
        return std::find(offered, offered + offeredCount, fourcc) != offered + offeredCount;
    };

    // Score each usable format: the wanted size first, then the wanted rate, then the
    // preference order above. TRY_FMT tells what the driver would give.
    const Candidate* best = nullptr;
    int bestScore = -1;
    for (const Candidate& c : kCandidates) {
        if (!isOffered(c.fourcc)) continue;
        if (choice_ != V4l2FormatChoice::Auto && choice_ != c.choice) continue;
#ifndef AM_V4L2_MJPEG
        if (isJpeg(c.fourcc) && choice_ == V4l2FormatChoice::Auto) continue;
#endif
        v4l2_format f{};
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.width = static_cast<uint32_t>(config_.width);
        f.fmt.pix.height = static_cast<uint32_t>(config_.height);
        f.fmt.pix.pixelformat = c.fourcc;
        f.fmt.pix.field = V4L2_FIELD_ANY;
        int w = config_.width, h = config_.height;
        if (io_.ioctl(fd, VIDIOC_TRY_FMT, &f) == 0) {
            if (f.fmt.pix.pixelformat != c.fourcc) continue;
            w = static_cast<int>(f.fmt.pix.width);
            h = static_cast<int>(f.fmt.pix.height);
        }
        const bool exact = w == config_.width && h == config_.height;
        const double fps = maxFps(fd, c.fourcc, w, h);
        const bool rateOk = fps < 0 || fps + 0.5 >= config_.fps;
        const int score = (exact ? 2 : 0) + (rateOk ? 1 : 0);
        if (score > bestScore) {
            best = &c;
            bestScore = score;
        }
    }
    if (!best) {
        std::string list;
        for (int i = 0; i < offeredCount; ++i) list += (i ? " " : "") + fourccText(offered[i]);
        std::string wanted;
        if (choice_ == V4l2FormatChoice::Auto) {
            wanted = "NV12, YU12, YUYV or MJPG";
        } else {
            for (const Candidate& c : kCandidates)
                if (c.choice == choice_) {
                    wanted = fourccText(c.fourcc);
                    break;
                }
        }
        return fail(path_ + " offers no " + wanted +
                    " capture format (it offers: " + (list.empty() ? "none" : list) + ")");
    }

    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = static_cast<uint32_t>(config_.width);
    f.fmt.pix.height = static_cast<uint32_t>(config_.height);
    f.fmt.pix.pixelformat = best->fourcc;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    if (const int rc = io_.ioctl(fd, VIDIOC_S_FMT, &f); rc < 0) {
        if (rc == -EBUSY) return fail(path_ + " is busy (another process is streaming from it)");
        return fail("VIDIOC_S_FMT " + fourccText(best->fourcc) + " on " + path_ + ": " +
                    errnoText(-rc));
    }
    if (f.fmt.pix.pixelformat != best->fourcc)
        return fail(path_ + " refused " + fourccText(best->fourcc) + " (it set " +
                    fourccText(f.fmt.pix.pixelformat) + ")");
    Negotiated n;
    n.fourcc = best->fourcc;
    n.width = static_cast<int>(f.fmt.pix.width);
    n.height = static_cast<int>(f.fmt.pix.height);
    n.bytesPerLine = f.fmt.pix.bytesperline;
    n.sizeImage = f.fmt.pix.sizeimage;
    if (n.width <= 0 || n.height <= 0 || n.width > 16384 || n.height > 16384)
        return fail(path_ + " set an invalid size " + std::to_string(n.width) + "x" +
                    std::to_string(n.height));
    // Drivers may leave bytesperline 0 for compressed formats; raw ones must fill it.
    if (!isJpeg(n.fourcc)) {
        const uint32_t minLine =
            static_cast<uint32_t>(best->frameFormat == PixelFormat::YUYV ? 2 * n.width : n.width);
        if (n.bytesPerLine == 0) n.bytesPerLine = minLine;
        if (n.bytesPerLine < minLine)
            return fail(path_ + " set bytesperline " + std::to_string(n.bytesPerLine) +
                        " below the row size");
    }
    return n;
}

void V4l2Camera::setFrameRate(int fd) {
    info_.fps = 0;
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (io_.ioctl(fd, VIDIOC_G_PARM, &parm) < 0) return;
    if ((parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) && config_.fps > 0) {
        parm.parm.capture.timeperframe = {1, static_cast<uint32_t>(config_.fps)};
        if (io_.ioctl(fd, VIDIOC_S_PARM, &parm) < 0) return;
    }
    const v4l2_fract t = parm.parm.capture.timeperframe;
    if (t.numerator > 0) info_.fps = double(t.denominator) / t.numerator;
}

Status V4l2Camera::layout(Buffer& b, const Negotiated& n) {
    Frame& f = b.frame;
    auto* mem = static_cast<uint8_t*>(b.memory);
    const size_t bpl = n.bytesPerLine, h = static_cast<size_t>(n.height);
    const size_t ch = (h + 1) / 2;
    f.width = n.width;
    f.height = n.height;
    f.planes = {};
    size_t need = 0;
    switch (n.fourcc) {
        case V4L2_PIX_FMT_NV12:
            f.format = PixelFormat::NV12;
            f.planeCount = 2;
            f.planes[0] = {mem, static_cast<std::ptrdiff_t>(bpl), bpl * h};
            f.planes[1] = {mem + bpl * h, static_cast<std::ptrdiff_t>(bpl), bpl * ch};
            need = bpl * (h + ch);
            break;
        case V4L2_PIX_FMT_YUV420: {
            const size_t cbpl = bpl / 2;
            f.format = PixelFormat::I420;
            f.planeCount = 3;
            f.planes[0] = {mem, static_cast<std::ptrdiff_t>(bpl), bpl * h};
            f.planes[1] = {mem + bpl * h, static_cast<std::ptrdiff_t>(cbpl), cbpl * ch};
            f.planes[2] = {mem + bpl * h + cbpl * ch, static_cast<std::ptrdiff_t>(cbpl), cbpl * ch};
            need = bpl * h + 2 * cbpl * ch;
            break;
        }
        case V4L2_PIX_FMT_YUYV:
            f.format = PixelFormat::YUYV;
            f.planeCount = 1;
            f.planes[0] = {mem, static_cast<std::ptrdiff_t>(bpl), bpl * h};
            need = bpl * h;
            break;
        default:  // MJPEG: the buffer is a byte stream, never handed out
            return {};
    }
    if (b.length < need)
        return fail(path_ + " gave a " + std::to_string(b.length) + "-byte buffer for a " +
                    std::to_string(need) + "-byte " + fourccText(n.fourcc) + " image");
    return {};
}

Status V4l2Camera::allocate(Ring& ring, const Negotiated& n) {
    const int fd = ring.fd.get();
    v4l2_requestbuffers req{};
    req.count = static_cast<uint32_t>(std::max(2, config_.bufferCount));
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (const int rc = io_.ioctl(fd, VIDIOC_REQBUFS, &req); rc < 0) {
        if (rc == -EBUSY) return fail(path_ + " is busy (another process is streaming from it)");
        return fail("VIDIOC_REQBUFS on " + path_ + ": " + errnoText(-rc));
    }
    if (req.count < 2)
        return fail(path_ + " granted " + std::to_string(req.count) +
                    " buffer(s); streaming needs at least 2");
    for (uint32_t i = 0; i < req.count; ++i) {
        v4l2_buffer qb{};
        qb.index = i;
        qb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        qb.memory = V4L2_MEMORY_MMAP;
        if (const int rc = io_.ioctl(fd, VIDIOC_QUERYBUF, &qb); rc < 0)
            return fail("VIDIOC_QUERYBUF on " + path_ + ": " + errnoText(-rc));
        auto b = std::make_unique<Buffer>();
        b->index = i;
        b->length = qb.length;
        b->frame.setOwner(this);
        int error = 0;
        b->memory = io_.mmap(fd, qb.length, static_cast<off_t>(qb.m.offset), &error);
        if (!b->memory) return fail("cannot map buffers of " + path_ + ": " + errnoText(error));
        ring.buffers.push_back(std::move(b));
        if (Status st = layout(*ring.buffers.back(), n); !st) return st;
    }
    return {};
}

int V4l2Camera::queue(Ring& ring, Buffer& b) {
    v4l2_buffer qb{};
    qb.index = b.index;
    qb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    qb.memory = V4L2_MEMORY_MMAP;
    const int rc = io_.ioctl(ring.fd.get(), VIDIOC_QBUF, &qb);
    if (rc == 0) b.queued = true;
    return rc;
}

void V4l2Camera::release(std::unique_ptr<Ring> ring) {
    if (ring->live) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        io_.ioctl(ring->fd.get(), VIDIOC_STREAMOFF, &type);
        ring->live = false;
    }
    for (auto& b : ring->buffers) b->queued = false;
    // Closing the fd frees the driver's queue; mapped buffers live on until unmapped.
    ring->fd.reset();
    if (ring->outstanding > 0) {
        retired_.push_back(std::move(ring));
        return;
    }
    for (auto& b : ring->buffers)
        if (b->memory) io_.munmap(b->memory, b->length);
}

void V4l2Camera::collectRetired() {
    for (auto it = retired_.begin(); it != retired_.end();) {
        if ((*it)->outstanding == 0) {
            for (auto& b : (*it)->buffers)
                if (b->memory) io_.munmap(b->memory, b->length);
            it = retired_.erase(it);
        } else {
            ++it;
        }
    }
}

void V4l2Camera::stop() {
    std::lock_guard lock(mutex_);
    if (ring_) release(std::move(ring_));
    ring_.reset();
    fourcc_ = 0;
}

void V4l2Camera::recycle(Frame& frame) {
    std::lock_guard lock(mutex_);
    if (ring_) {
        for (auto& b : ring_->buffers) {
            if (&b->frame != &frame) continue;
            --ring_->outstanding;
            // A failed QBUF (device gone) shows up as ENODEV at the next DQBUF.
            if (ring_->live) queue(*ring_, *b);
            return;
        }
    }
    for (auto& ring : retired_) {
        for (auto& b : ring->buffers) {
            if (&b->frame != &frame) continue;
            if (--ring->outstanding == 0) {
                collectRetired();
                returned_.notify_all();
            }
            return;
        }
    }
}

int V4l2Camera::buffersInRing() const {
    std::lock_guard lock(mutex_);
    return ring_ ? static_cast<int>(ring_->buffers.size()) : 0;
}

CaptureStatus V4l2Camera::capture(FrameRef& out, int timeoutMs) {
    const int64_t deadline = monotonicUs() + int64_t{timeoutMs} * 1000;
    // Nothing in time because the consumer holds every buffer (or, decoding MJPEG, every
    // slot) is a slow consumer, not a stalled camera: Starved rather than Timeout.
    bool allHeld = false, dropped = false;
    const auto nothing = [&] {
        return allHeld || dropped ? CaptureStatus::Starved : CaptureStatus::Timeout;
    };
    for (;;) {
        int fd;
        {
            std::lock_guard lock(mutex_);
            if (!ring_ || !ring_->live) {
                error_ = "camera " + uriText_ + ": not started";
                return CaptureStatus::Error;
            }
            fd = ring_->fd.get();
            allHeld = ring_->outstanding >= static_cast<int>(ring_->buffers.size());
        }
        const int64_t leftUs = deadline - monotonicUs();
        const int waitMs = leftUs <= 0 ? 0 : static_cast<int>((leftUs + 999) / 1000);
        short revents = 0;
        const int rc = io_.poll(fd, POLLIN, waitMs, &revents);
        if (rc == 0 || rc == -EINTR) return nothing();
        if (rc < 0) {
            error_ = "camera " + uriText_ + ": poll: " + errnoText(-rc);
            return CaptureStatus::Error;
        }

        v4l2_buffer dq{};
        dq.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        dq.memory = V4L2_MEMORY_MMAP;
        std::unique_lock lock(mutex_);
        if (!ring_ || !ring_->live) {
            error_ = "camera " + uriText_ + ": stopped while capturing";
            return CaptureStatus::Error;
        }
        const int dqrc = io_.ioctl(fd, VIDIOC_DQBUF, &dq);
        if (dqrc == -EAGAIN) {
            if (monotonicUs() >= deadline) return nothing();
            continue;
        }
        if (dqrc == -ENODEV) {
            error_ = "camera " + uriText_ + ": " + path_ + " was disconnected";
            ring_->live = false;
            return CaptureStatus::Disconnected;
        }
        if (dqrc < 0) {
            error_ = "camera " + uriText_ + ": VIDIOC_DQBUF: " + errnoText(-dqrc);
            return CaptureStatus::Error;
        }
        if (dq.index >= ring_->buffers.size()) {
            error_ = "camera " + uriText_ + ": driver returned buffer " + std::to_string(dq.index) +
                     " of " + std::to_string(ring_->buffers.size());
            return CaptureStatus::Error;
        }
        Buffer& b = *ring_->buffers[dq.index];
        b.queued = false;
        const bool monotonic =
            (dq.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
        const int64_t stamp = monotonic
                                  ? int64_t{dq.timestamp.tv_sec} * 1000000 + dq.timestamp.tv_usec
                                  : monotonicUs();

        if (isJpeg(fourcc_)) {
            lock.unlock();
            const CaptureStatus st = decodeInto(b, dq, out);
            if (st == CaptureStatus::Ok) {
                out->sequence = dq.sequence;
                out->timestampUs = stamp;
                return st;
            }
            if (st != CaptureStatus::Starved) return st;
            dropped = true;
            if (monotonicUs() >= deadline) return CaptureStatus::Starved;
            continue;  // every slot held: the frame was dropped, wait for the next
        }

        ++ring_->outstanding;
        b.frame.sequence = dq.sequence;
        b.frame.timestampUs = stamp;
        b.frame.corrupt = (dq.flags & V4L2_BUF_FLAG_ERROR) != 0;
        lock.unlock();
        out = FrameRef(&b.frame);  // may recycle the caller's previous frame: no lock held
        return CaptureStatus::Ok;
    }
}

CaptureStatus V4l2Camera::decodeInto([[maybe_unused]] Buffer& b,
                                     [[maybe_unused]] const v4l2_buffer& dq,
                                     [[maybe_unused]] FrameRef& out) {
#ifdef AM_V4L2_MJPEG
    FrameRef slot = pool_.acquire(0);
    CaptureStatus result = CaptureStatus::Ok;
    if (slot) {
        bool damaged = false;
        const size_t used = std::min<size_t>(dq.bytesused, b.length);
        Status st = decoder_->decode(static_cast<const uint8_t*>(b.memory), used, *slot, &damaged);
        // An undecodable frame (a USB glitch) is delivered marked corrupt, not as an error:
        // the tracker skips it and the next one is usually fine.
        slot->corrupt = !st || damaged || (dq.flags & V4L2_BUF_FLAG_ERROR);
    } else {
        result = CaptureStatus::Starved;  // every slot is held downstream
    }
    {
        std::lock_guard lock(mutex_);
        if (ring_ && ring_->live && queue(*ring_, b) == -ENODEV) {
            error_ = "camera " + uriText_ + ": " + path_ + " was disconnected";
            ring_->live = false;
            return CaptureStatus::Disconnected;
        }
    }
    if (slot) out = std::move(slot);
    return result;
#else
    error_ = "camera " + uriText_ + ": MJPEG decoding was not built";
    return CaptureStatus::Error;
#endif
}

CameraInfo V4l2Camera::info() const {
    std::lock_guard lock(mutex_);
    return info_;
}

std::string V4l2Camera::error() const {
    std::lock_guard lock(mutex_);
    return error_;
}

Result<std::unique_ptr<Camera>> openV4l2Camera(const Uri& uri, const CameraConfig& config) {
    if (Status st = uri.onlyParams({"format"}); !st) return Error{"camera: " + st.error()};
    if (uri.path.empty())
        return am::fail("camera " + uri.text + ": needs a device path, e.g. v4l2:/dev/video0");
    V4l2FormatChoice choice = V4l2FormatChoice::Auto;
    if (auto it = uri.params.find("format"); it != uri.params.end()) {
        const std::string& v = it->second;
        if (v == "auto")
            choice = V4l2FormatChoice::Auto;
        else if (v == "nv12")
            choice = V4l2FormatChoice::Nv12;
        else if (v == "i420" || v == "yu12")
            choice = V4l2FormatChoice::I420;
        else if (v == "yuyv")
            choice = V4l2FormatChoice::Yuyv;
        else if (v == "mjpeg")
            choice = V4l2FormatChoice::Mjpeg;
        else
            return am::fail("camera " + uri.text + ": format='" + v +
                            "' is not one of auto, nv12, i420, yuyv, mjpeg");
    }
    return std::unique_ptr<Camera>(
        std::make_unique<V4l2Camera>(uri.text, uri.path, config, choice, systemV4l2Io()));
}

}  // namespace am::hal
