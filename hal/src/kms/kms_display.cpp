// The DRM/KMS display (kmscube's common.c): a GBM surface on the chosen card, EGL on the
// GBM platform, a GLES 3 context current on the thread that called start(); present()
// swaps, takes the front buffer object, gives it a KMS framebuffer (kept in the buffer
// object's user data and removed with it) and flips to it through KmsScanout.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <drm_fourcc.h>
#include <gbm.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "backends.h"
#include "core/handles.h"
#include "core/log.h"
#include "kms_io.h"
#include "kms_output.h"
#include "kms_scanout.h"

namespace am::hal {
namespace {

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)); p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string eglError() {
    char buf[32];
    std::snprintf(buf, sizeof buf, "EGL error 0x%04x", static_cast<unsigned>(eglGetError()));
    return buf;
}

// The framebuffer of one buffer object, in its user data; removed when the BO dies.
struct BoFramebuffer {
    DrmIo* io;
    int fd;
    uint32_t fbId;
    static void destroy(gbm_bo*, void* data) {
        auto* fb = static_cast<BoFramebuffer*>(data);
        fb->io->rmFb(fb->fd, fb->fbId);
        delete fb;
    }
};

class KmsDisplay final : public Display {
public:
    KmsDisplay(std::string uriText, KmsWanted wanted, bool allowAtomic, const DisplayConfig& config,
               DrmIo& io)
        : uriText_(std::move(uriText)),
          wanted_(std::move(wanted)),
          allowAtomic_(allowAtomic),
          config_(config),
          io_(io) {}
    ~KmsDisplay() override { stop(); }

    Status start() override;
    void stop() override;
    int width() const override { return card_.fd >= 0 ? card_.output.mode.hdisplay : 0; }
    int height() const override { return card_.fd >= 0 ? card_.output.mode.vdisplay : 0; }
    unsigned framebuffer() const override { return 0; }
    Status present() override;
    // present() waits for each flip (bounded; while the display is stuck, for at most one
    // refresh), so the renderer may redraw between camera frames at the display's rate.
    bool vsync() const override { return true; }
    // The connector unplugged or the card gone, asked of the device after the failure.
    bool lost() const override { return scanout_ && scanout_->gone(); }

private:
    Error failure(const std::string& what) const {
        return fail("display " + uriText_ + ": " + what);
    }
    Status startEgl();
    Result<uint32_t> framebufferFor(gbm_bo* bo);

    const std::string uriText_;
    const KmsWanted wanted_;
    const bool allowAtomic_;
    const DisplayConfig config_;
    DrmIo& io_;

    KmsCard card_;
    std::unique_ptr<KmsScanout> scanout_;
    gbm_device* gbm_ = nullptr;
    gbm_surface* surface_ = nullptr;
    // Buffers the scanout still reads: locked until a later flip has replaced them.
    gbm_bo* onScreen_ = nullptr;
    gbm_bo* inFlight_ = nullptr;  // committed, its flip not completed (a stuck display)

    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
    EGLSurface eglSurface_ = EGL_NO_SURFACE;
    PFNEGLCREATESYNCKHRPROC createSync_ = nullptr;
    PFNEGLDESTROYSYNCKHRPROC destroySync_ = nullptr;
    PFNEGLDUPNATIVEFENCEFDANDROIDPROC dupFence_ = nullptr;
};

Status KmsDisplay::start() {
    if (card_.fd >= 0) return {};
    auto card = openCard(io_, wanted_);
    if (!card) return failure(card.error());
    card_ = std::move(*card);
    if (!io_.isMaster(card_.fd))
        log(LogLevel::Warn,
            "display %s: not DRM master on %s (a desktop, Plymouth or another "
            "instance holds the display); mode setting will fail",
            uriText_.c_str(), card_.path.c_str());

    scanout_ = std::make_unique<KmsScanout>(io_, card_.fd, card_.path, card_.output, allowAtomic_);
    if (Status st = scanout_->init(); !st) {
        stop();
        return failure(st.error());
    }
    const int w = card_.output.mode.hdisplay, h = card_.output.mode.vdisplay;
    gbm_ = gbm_create_device(card_.fd);
    if (!gbm_) {
        stop();
        return failure("cannot create a GBM device on " + card_.path);
    }
    surface_ = gbm_surface_create(gbm_, static_cast<uint32_t>(w), static_cast<uint32_t>(h),
                                  GBM_FORMAT_XRGB8888, GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING);
    if (!surface_) {
        stop();
        return failure("cannot create a " + std::to_string(w) + "x" + std::to_string(h) +
                       " XRGB8888 scanout surface on " + card_.path);
    }
    if (Status st = startEgl(); !st) {
        stop();
        return st;
    }
    log(LogLevel::Info, "display %s: %s %s on %s, %s page flips%s", uriText_.c_str(),
        card_.output.connectorName.c_str(), modeName(card_.output.mode).c_str(), card_.path.c_str(),
        scanout_->atomic() ? "atomic" : "legacy",
        dupFence_ && scanout_->atomic() ? " with render fences" : "");
    return {};
}

Status KmsDisplay::startEgl() {
    const char* clientExts = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (hasExtension(clientExts, "EGL_KHR_platform_gbm") ||
        hasExtension(clientExts, "EGL_MESA_platform_gbm")) {
        auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
            eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (getPlatformDisplay) display_ = getPlatformDisplay(EGL_PLATFORM_GBM_KHR, gbm_, nullptr);
    }
    if (display_ == EGL_NO_DISPLAY)
        display_ = eglGetDisplay(reinterpret_cast<EGLNativeDisplayType>(gbm_));
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr))
        return failure("cannot initialise EGL on GBM (" + card_.path + "): " + eglError());
    if (!eglBindAPI(EGL_OPENGL_ES_API)) return failure("cannot bind GLES: " + eglError());

    // A config whose native visual is the surface's format (kmscube's match_config_to_visual),
    // multisampled if asked and offered.
    EGLConfig config = nullptr;
    for (int samples : {config_.samples, 0}) {
        const EGLint attribs[] = {EGL_SURFACE_TYPE,
                                  EGL_WINDOW_BIT,
                                  EGL_RED_SIZE,
                                  8,
                                  EGL_GREEN_SIZE,
                                  8,
                                  EGL_BLUE_SIZE,
                                  8,
                                  EGL_ALPHA_SIZE,
                                  0,
                                  EGL_RENDERABLE_TYPE,
                                  EGL_OPENGL_ES3_BIT,
                                  EGL_SAMPLES,
                                  samples > 0 ? samples : 0,
                                  EGL_NONE};
        EGLint count = 0;
        EGLConfig configs[64];
        if (!eglChooseConfig(display_, attribs, configs, 64, &count)) continue;
        for (EGLint i = 0; i < count && !config; ++i) {
            EGLint visual = 0;
            if (eglGetConfigAttrib(display_, configs[i], EGL_NATIVE_VISUAL_ID, &visual) &&
                static_cast<uint32_t>(visual) == GBM_FORMAT_XRGB8888)
                config = configs[i];
        }
        if (config || samples <= 0) break;
    }
    if (!config) return failure("no EGL config for an XRGB8888 GLES 3 window on " + card_.path);

    const EGLint contextAttribs[] = {EGL_CONTEXT_CLIENT_VERSION, 3, EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, contextAttribs);
    if (context_ == EGL_NO_CONTEXT) return failure("cannot create a GLES 3 context: " + eglError());
    eglSurface_ = eglCreateWindowSurface(display_, config,
                                         reinterpret_cast<EGLNativeWindowType>(surface_), nullptr);
    if (eglSurface_ == EGL_NO_SURFACE)
        return failure("cannot create the EGL window surface: " + eglError());
    if (!eglMakeCurrent(display_, eglSurface_, eglSurface_, context_))
        return failure("cannot make the GLES context current: " + eglError());

    const char* exts = eglQueryString(display_, EGL_EXTENSIONS);
    if (hasExtension(exts, "EGL_ANDROID_native_fence_sync") &&
        hasExtension(exts, "EGL_KHR_fence_sync")) {
        createSync_ =
            reinterpret_cast<PFNEGLCREATESYNCKHRPROC>(eglGetProcAddress("eglCreateSyncKHR"));
        destroySync_ =
            reinterpret_cast<PFNEGLDESTROYSYNCKHRPROC>(eglGetProcAddress("eglDestroySyncKHR"));
        dupFence_ = reinterpret_cast<PFNEGLDUPNATIVEFENCEFDANDROIDPROC>(
            eglGetProcAddress("eglDupNativeFenceFDANDROID"));
        if (!createSync_ || !destroySync_ || !dupFence_) {
            createSync_ = nullptr;  // no fences: the atomic commits carry none
            dupFence_ = nullptr;
        }
    }
    return {};
}

Result<uint32_t> KmsDisplay::framebufferFor(gbm_bo* bo) {
    if (auto* fb = static_cast<BoFramebuffer*>(gbm_bo_get_user_data(bo))) return fb->fbId;
    KmsBufferInfo info;
    info.width = gbm_bo_get_width(bo);
    info.height = gbm_bo_get_height(bo);
    info.format = gbm_bo_get_format(bo);
    info.modifier = gbm_bo_get_modifier(bo);
    info.planeCount = std::min(4, gbm_bo_get_plane_count(bo));
    for (int i = 0; i < info.planeCount; ++i) {
        info.handles[i] = gbm_bo_get_handle_for_plane(bo, i).u32;
        info.pitches[i] = gbm_bo_get_stride_for_plane(bo, i);
        info.offsets[i] = gbm_bo_get_offset(bo, i);
    }
    auto id = addFramebuffer(io_, card_.fd, info);
    if (!id) return Error{id.error()};
    // One allocation per buffer object (a surface has 2-4), not per frame.
    gbm_bo_set_user_data(bo, new BoFramebuffer{&io_, card_.fd, *id}, &BoFramebuffer::destroy);
    return *id;
}

Status KmsDisplay::present() {
    if (!surface_) return failure("not started");
    EGLSyncKHR sync = EGL_NO_SYNC_KHR;
    if (dupFence_ && scanout_->atomic()) {
        const EGLint attribs[] = {EGL_SYNC_NATIVE_FENCE_FD_ANDROID, EGL_NO_NATIVE_FENCE_FD_ANDROID,
                                  EGL_NONE};
        sync = createSync_(display_, EGL_SYNC_NATIVE_FENCE_ANDROID, attribs);
    }
    if (!eglSwapBuffers(display_, eglSurface_)) {
        if (sync != EGL_NO_SYNC_KHR) destroySync_(display_, sync);
        return failure("eglSwapBuffers failed: " + eglError());
    }
    UniqueFd fence;
    if (sync != EGL_NO_SYNC_KHR) {
        fence.reset(dupFence_(display_, sync));  // valid once the swap flushed the commands
        destroySync_(display_, sync);
    }
    gbm_bo* bo = gbm_surface_lock_front_buffer(surface_);
    if (!bo) return failure("no front buffer after the swap");
    auto fb = framebufferFor(bo);
    Status shown = fb ? scanout_->show(*fb, fence.get()) : Status(Error{fb.error()});
    fence.reset();
    if (!shown) {
        gbm_surface_release_buffer(surface_, bo);
        return failure(shown.error());
    }
    // Each buffer goes back to the surface for drawing once the scanout no longer reads
    // it: neither on the screen nor in flight (a frame dropped while the display is stuck
    // goes back at once).
    gbm_bo* onScreen = nullptr;
    gbm_bo* inFlight = nullptr;
    for (gbm_bo* b : {onScreen_, inFlight_, bo}) {
        if (!b || b == onScreen || b == inFlight) continue;
        const uint32_t id = static_cast<BoFramebuffer*>(gbm_bo_get_user_data(b))->fbId;
        if (id == scanout_->onScreen())
            onScreen = b;
        else if (id == scanout_->inFlight())
            inFlight = b;
        else
            gbm_surface_release_buffer(surface_, b);
    }
    onScreen_ = onScreen;
    inFlight_ = inFlight;
    return {};
}

void KmsDisplay::stop() {
    if (card_.fd < 0) return;
    // Order matters: give the CRTC back before our framebuffers go (removing the one on
    // screen would switch the display off), then EGL, whose surface owns the BOs (their
    // user data removes the framebuffers), then GBM, then the card.
    if (scanout_) scanout_->restore();
    for (gbm_bo* b : {onScreen_, inFlight_})
        if (b && surface_) gbm_surface_release_buffer(surface_, b);
    onScreen_ = nullptr;
    inFlight_ = nullptr;
    if (display_ != EGL_NO_DISPLAY) {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (eglSurface_ != EGL_NO_SURFACE) eglDestroySurface(display_, eglSurface_);
        if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
        eglTerminate(display_);
    }
    display_ = EGL_NO_DISPLAY;
    context_ = EGL_NO_CONTEXT;
    eglSurface_ = EGL_NO_SURFACE;
    createSync_ = nullptr;
    destroySync_ = nullptr;
    dupFence_ = nullptr;
    if (surface_) gbm_surface_destroy(surface_);
    surface_ = nullptr;
    if (gbm_) gbm_device_destroy(gbm_);
    gbm_ = nullptr;
    scanout_.reset();
    io_.close(card_.fd);
    card_ = KmsCard{};
}

}  // namespace

Result<std::unique_ptr<Display>> openKmsDisplay(const Uri& uri, const DisplayConfig& config) {
    if (Status st = uri.onlyParams({"card", "mode", "atomic"}); !st)
        return Error{"display: " + st.error()};
    KmsWanted wanted;
    wanted.connector = uri.path;
    if (auto it = uri.params.find("card"); it != uri.params.end()) wanted.card = it->second;
    if (auto it = uri.params.find("mode"); it != uri.params.end()) wanted.mode = it->second;
    auto atomic = uri.boolParam("atomic", true);
    if (!atomic) return Error{"display: " + atomic.error()};
    return std::unique_ptr<Display>(
        std::make_unique<KmsDisplay>(uri.text, std::move(wanted), *atomic, config, libdrmIo()));
}

}  // namespace am::hal
