// The headless display: GLES into an offscreen framebuffer (multisampled where offered),
// read back each frame and written as DIR/out.y4m, with a PNG snapshot every N frames.
//
//   headless:DIR[?present_ms=N&lose_at=N&return_ms=N]
//
// Like the simulated cameras' faults, for tests: present_ms makes each present() take at
// least that long (a slow display or renderer); lose_at makes that present() (counted
// from 0 over the display's life) fail as a display that went away, and start() is then
// refused for return_ms (default 1000) as a screen that is not there. A display started
// again after a loss goes on writing the same out.y4m.
#include <GLES3/gl3.h>
#include <libyuv.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include "backends.h"
#include "core/clock.h"
#include "core/handles.h"
#include "core/image_io.h"
#include "headless/egl_context.h"

namespace am::hal {
namespace {

struct HeadlessFaults {
    long presentMs = 0;
    long loseAt = -1;
    long returnMs = 1000;
};

class HeadlessDisplay final : public Display {
public:
    HeadlessDisplay(std::string uri, std::string dir, const DisplayConfig& config,
                    HeadlessFaults faults)
        : uri_(std::move(uri)), dir_(std::move(dir)), config_(config), faults_(faults) {}
    ~HeadlessDisplay() override { stop(); }

    Status start() override {
        if (lostAtUs_ != 0) {
            if (monotonicUs() < lostAtUs_ + faults_.returnMs * 1000)
                return fail("display " + uri_ + ": not present (simulated loss)");
            lostAtUs_ = 0;
        }
        lost_ = false;
        std::error_code ec;
        std::filesystem::create_directories(dir_, ec);
        if (ec) return fail("display " + uri_ + ": cannot create " + dir_ + ": " + ec.message());
        const std::string videoPath = dir_ + "/out.y4m";
        // The first start writes the header; one after a loss appends whole frames to it.
        video_ = UniqueFile(videoPath.c_str(), startedOnce_ ? "ab" : "wb");
        if (!video_.isValid())
            return fail("display " + uri_ + ": cannot write " + videoPath + ": " +
                        errnoText(errno));
        if (!startedOnce_)
            std::fprintf(video_.get(), "YUV4MPEG2 W%d H%d F%d:1 Ip A1:1 C420jpeg\n", config_.width,
                         config_.height, config_.fps);
        startedOnce_ = true;

        if (auto s = egl_.create(); !s) return s;
        if (auto s = createFramebuffers(); !s) return s;

        const size_t w = static_cast<size_t>(config_.width),
                     h = static_cast<size_t>(config_.height);
        rgba_.resize(w * h * 4);
        yuv_.resize(w * h + 2 * ((w + 1) / 2) * ((h + 1) / 2));
        snapshot_.width = config_.width;
        snapshot_.height = config_.height;
        snapshot_.pixels.resize(w * h * 3);
        return {};
    }

    void stop() override {
        video_.close();
        if (drawFbo_) {
            glDeleteFramebuffers(1, &drawFbo_);
            glDeleteRenderbuffers(2, drawRb_);
            if (resolveFbo_ != drawFbo_) {
                glDeleteFramebuffers(1, &resolveFbo_);
                glDeleteRenderbuffers(1, &resolveRb_);
            }
            drawFbo_ = resolveFbo_ = 0;
        }
        egl_.destroy();
    }

    int width() const override { return config_.width; }
    int height() const override { return config_.height; }
    unsigned framebuffer() const override { return drawFbo_; }

    bool lost() const override { return lost_; }

    Status present() override {
        if (presents_++ == faults_.loseAt) {
            lost_ = true;
            lostAtUs_ = monotonicUs();
            return fail("display " + uri_ + ": gone (simulated loss)");
        }
        if (faults_.presentMs > 0)
            std::this_thread::sleep_for(std::chrono::milliseconds(faults_.presentMs));
        const int w = config_.width, h = config_.height;
        if (resolveFbo_ != drawFbo_) {
            glBindFramebuffer(GL_READ_FRAMEBUFFER, drawFbo_);
            glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolveFbo_);
            glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, resolveFbo_);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba_.data());
        glBindFramebuffer(GL_FRAMEBUFFER, drawFbo_);
        if (const GLenum err = glGetError(); err != GL_NO_ERROR)
            return fail("display " + uri_ + ": GL error 0x" + std::to_string(err) +
                        " in read-back");

        // GL's rows run bottom-up: a negative height flips while converting. libyuv's
        // "ABGR" is R, G, B, A in memory, which is what glReadPixels(GL_RGBA) gives.
        const int cw = (w + 1) / 2, ch = (h + 1) / 2;
        uint8_t* y = yuv_.data();
        uint8_t* u = y + static_cast<size_t>(w) * h;
        uint8_t* v = u + static_cast<size_t>(cw) * ch;
        libyuv::ABGRToI420(rgba_.data(), w * 4, y, w, u, cw, v, cw, w, -h);
        // Flushed frame by frame, so that out.y4m holds whole frames whenever the process ends.
        if (std::fputs("FRAME\n", video_.get()) < 0 ||
            std::fwrite(yuv_.data(), 1, yuv_.size(), video_.get()) != yuv_.size() ||
            std::fflush(video_.get()) != 0)
            return fail("display " + uri_ + ": cannot write " + dir_ +
                        "/out.y4m: " + errnoText(errno));

        if (config_.snapshotEvery > 0 && frames_ % config_.snapshotEvery == 0) {
            // libyuv's ARGB is B, G, R, A in memory and RGB24 is B, G, R: so this drops the
            // alpha of our R, G, B, A without reordering; the rows are flipped after.
            libyuv::ARGBToRGB24(rgba_.data(), w * 4, snapshot_.pixels.data(), w * 3, w, h);
            flipRows(snapshot_);
            char name[32];
            std::snprintf(name, sizeof name, "/frame_%06ld.png", frames_);
            if (auto s = savePng(dir_ + name, snapshot_); !s)
                return fail("display " + uri_ + ": " + s.error());
        }
        ++frames_;
        return {};
    }

private:
    Status createFramebuffers() {
        const int w = config_.width, h = config_.height;
        GLint maxSamples = 0;
        glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
        const int samples = std::min(config_.samples, static_cast<int>(maxSamples));

        glGenFramebuffers(1, &drawFbo_);
        glGenRenderbuffers(2, drawRb_);
        glBindRenderbuffer(GL_RENDERBUFFER, drawRb_[0]);
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
        glBindRenderbuffer(GL_RENDERBUFFER, drawRb_[1]);
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH24_STENCIL8, w, h);
        glBindFramebuffer(GL_FRAMEBUFFER, drawFbo_);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  drawRb_[0]);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                                  drawRb_[1]);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return fail("display " + uri_ + ": the offscreen framebuffer is incomplete");

        resolveFbo_ = drawFbo_;
        if (samples > 0) {
            glGenFramebuffers(1, &resolveFbo_);
            glGenRenderbuffers(1, &resolveRb_);
            glBindRenderbuffer(GL_RENDERBUFFER, resolveRb_);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
            glBindFramebuffer(GL_FRAMEBUFFER, resolveFbo_);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                      resolveRb_);
            if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
                return fail("display " + uri_ + ": the resolve framebuffer is incomplete");
        }
        glBindFramebuffer(GL_FRAMEBUFFER, drawFbo_);
        glViewport(0, 0, w, h);
        return {};
    }

    static void flipRows(RgbImage& image) {
        const size_t stride = static_cast<size_t>(image.width) * 3;
        for (int y = 0; y < image.height / 2; ++y)
            std::swap_ranges(image.row(y), image.row(y) + stride, image.row(image.height - 1 - y));
    }

    std::string uri_;
    std::string dir_;
    DisplayConfig config_;
    SurfacelessEgl egl_;
    GLuint drawFbo_ = 0, resolveFbo_ = 0;
    GLuint drawRb_[2] = {0, 0};
    GLuint resolveRb_ = 0;
    UniqueFile video_;
    std::vector<uint8_t> rgba_;
    std::vector<uint8_t> yuv_;
    RgbImage snapshot_;
    long frames_ = 0;
    const HeadlessFaults faults_;
    long presents_ = 0;
    bool startedOnce_ = false;
    bool lost_ = false;
    int64_t lostAtUs_ = 0;
};

}  // namespace

Result<std::unique_ptr<Display>> openHeadlessDisplay(const Uri& uri, const DisplayConfig& config) {
    if (uri.path.empty())
        return fail("display '" + uri.text + "': missing output folder (headless:DIR)");
    if (auto s = uri.onlyParams({"present_ms", "lose_at", "return_ms"}); !s)
        return fail("display " + s.error());
    if (config.width < 16 || config.height < 16 || config.width > 4096 || config.height > 4096)
        return fail("display '" + uri.text + "': size " + std::to_string(config.width) + "x" +
                    std::to_string(config.height) + " is out of range [16, 4096]");
    auto presentMs = uri.intParam("present_ms", 0, 0, 60000);
    auto loseAt = uri.intParam("lose_at", -1, 0, 1L << 40);
    auto returnMs = uri.intParam("return_ms", 1000, 0, 600000);
    for (const std::string* e : {&presentMs.error(), &loseAt.error(), &returnMs.error()})
        if (!e->empty()) return fail("display " + *e);
    return std::unique_ptr<Display>(std::make_unique<HeadlessDisplay>(
        uri.text, uri.path, config, HeadlessFaults{*presentMs, *loseAt, *returnMs}));
}

}  // namespace am::hal
