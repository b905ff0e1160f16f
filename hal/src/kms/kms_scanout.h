// Putting buffers on the screen (kmscube's drm-legacy and drm-atomic): a framebuffer per
// buffer object, the first mode set, then one page flip per frame paced by vsync.
//
// Atomic where the driver has it (a commit per frame, with the renderer's fence as
// IN_FENCE_FD when EGL can export one; without fences, as with software rasterisers, the
// commit simply carries none), legacy SetCrtc + PageFlip otherwise or when the driver
// refuses the first atomic commit. A failed flip is checked against the connector's state,
// so an unplugged screen is reported as such. restore() puts back the CRTC found at init.
//
// Every wait is bounded. On the atomic path the first mode set is a non-blocking commit
// whose completion is waited for like a flip (the legacy mode set is one blocking ioctl,
// whose waits the kernel bounds). A flip that does not complete within kFlipTimeoutMs
// leaves the display "stuck": one line in the log, then each show() waits at most one
// refresh for the late flip (so a render loop stays paced) and drops its frame; every
// kRetryMs a new commit is tried, in case the kernel finished the flip but lost its
// event. When flips complete again, one line says so.
#pragma once

#include <cstdint>
#include <string>

#include "core/result.h"
#include "kms_io.h"
#include "kms_output.h"

namespace am::hal {

// What a buffer object gives for scanout (gbm_bo_get_* in the real display).
struct KmsBufferInfo {
    uint32_t width = 0;
    uint32_t height = 0;
    uint32_t format = 0;  // DRM_FORMAT_*
    int planeCount = 1;
    uint32_t handles[4] = {};
    uint32_t pitches[4] = {};
    uint32_t offsets[4] = {};
    uint64_t modifier = 0;  // DRM_FORMAT_MOD_INVALID when the allocator did not say
};

// A KMS framebuffer for the buffer: with DRM_MODE_FB_MODIFIERS only for a real modifier
// (passing DRM_FORMAT_MOD_INVALID with the flag fails on vkms, bochs and others).
Result<uint32_t> addFramebuffer(DrmIo& io, int fd, const KmsBufferInfo& buffer);

class KmsScanout {
public:
    // Borrows io and the card's fd for its lifetime. `card` names the device in messages.
    KmsScanout(DrmIo& io, int fd, std::string card, const KmsOutput& output, bool allowAtomic);
    ~KmsScanout();
    KmsScanout(const KmsScanout&) = delete;
    KmsScanout& operator=(const KmsScanout&) = delete;

    // Saves the CRTC's state and chooses atomic or legacy.
    Status init();
    bool atomic() const { return atomic_; }
    // Offers fb for the screen: the first call sets the mode, later ones flip and wait
    // (bounded) for the flip. Afterwards onScreen() and inFlight() say where fb went: on
    // the screen, still in flight (the display is stuck), or neither (dropped while an
    // earlier flip is in flight), so the caller knows which buffers it may draw into
    // again. The fence (or -1) stays the caller's to close.
    Status show(uint32_t fbId, int inFenceFd);
    // The framebuffer on the screen (0 before the first mode set completed) and the one
    // whose flip has not completed yet (0: none).
    uint32_t onScreen() const { return onScreen_; }
    uint32_t inFlight() const { return inFlight_; }
    // A flip did not complete within kFlipTimeoutMs and has not completed since.
    bool stuck() const { return stuckSinceMs_ >= 0; }
    // Asked of the device (after a failure): the connector is unplugged or the card is
    // gone, so the display may come back later (a new card, output and scanout).
    bool gone() const;
    // The CRTC as init() found it (console or another client's framebuffer), where the
    // device still answers: after a flip that never completed it is left alone (one line
    // in the log) rather than blocking on the device. Bounded like show().
    void restore();

    static constexpr int kFlipTimeoutMs = 500;
    static constexpr int kRetryMs = 1000;
    // How long restore() gives a late flip before leaving the CRTC alone.
    static constexpr int kRestoreWaitMs = 200;

private:
    bool initAtomic();
    void fillPlane(KmsAtomicRequest& req, uint32_t fbId, uint32_t x, uint32_t y,
                   const KmsMode& mode) const;
    Status modeSetAtomic(uint32_t fbId, int inFenceFd);
    Status modeSetLegacy(uint32_t fbId);
    int commitFlip(uint32_t fbId, int inFenceFd);
    Status awaitFlip(uint32_t fbId, int64_t startMs, const char* what);
    bool settleInFlight(int timeoutMs);
    Status busy(int64_t nowMs);
    void reportStuck(const char* what);
    void restoreAtomic();
    Error failure(const std::string& what, int rc) const;

    DrmIo& io_;
    const int fd_;
    const std::string card_;
    const KmsOutput output_;
    const bool allowAtomic_;
    const int frameMs_;  // one refresh, for the paced waits while stuck

    bool atomic_ = false;
    bool modeSet_ = false;
    bool saved_ = false;
    KmsCrtcState savedCrtc_;
    uint32_t modeBlob_ = 0;
    uint32_t planeId_ = 0;
    struct {
        uint32_t connCrtcId, crtcModeId, crtcActive;
        uint32_t fbId, crtcId, srcX, srcY, srcW, srcH, crtcX, crtcY, crtcW, crtcH, inFenceFd;
    } prop_{};

    uint32_t onScreen_ = 0;
    uint32_t inFlight_ = 0;
    int64_t stuckSinceMs_ = -1;  // when the flip in flight was declared stuck
    int64_t lastTryMs_ = 0;      // the last commit tried while stuck
    long dropped_ = 0;           // frames not shown while stuck
};

}  // namespace am::hal
