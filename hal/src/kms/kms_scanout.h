// Putting buffers on the screen (kmscube's drm-legacy and drm-atomic): a framebuffer per
// buffer object, the first mode set, then one page flip per frame paced by vsync.
//
// Atomic where the driver has it (a commit per frame, with the renderer's fence as
// IN_FENCE_FD when EGL can export one; without fences, as with software rasterisers, the
// commit simply carries none), legacy SetCrtc + PageFlip otherwise or when the driver
// refuses the first atomic commit. A failed flip is checked against the connector's state,
// so an unplugged screen is reported as such. restore() puts back the CRTC found at init.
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
    // Shows fb: the first call sets the mode, later ones flip and wait for the flip. The
    // fence (or -1) stays the caller's to close.
    Status show(uint32_t fbId, int inFenceFd);
    // The CRTC as init() found it (console or another client's framebuffer).
    void restore();

    static constexpr int kFlipTimeoutMs = 1000;

private:
    bool initAtomic();
    Status showAtomic(uint32_t fbId, int inFenceFd);
    Status showLegacy(uint32_t fbId);
    Error failure(const std::string& what, int rc) const;

    DrmIo& io_;
    const int fd_;
    const std::string card_;
    const KmsOutput output_;
    const bool allowAtomic_;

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
};

}  // namespace am::hal
