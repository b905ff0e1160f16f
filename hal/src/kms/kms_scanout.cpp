#include "kms_scanout.h"

#include <drm_fourcc.h>

#include <cerrno>

#include "core/log.h"

namespace am::hal {
namespace {
// Mode sets (ours and the restore) do not block in the kernel: their completion comes as
// an event, waited for with a bound like a flip's.
constexpr uint32_t kModeSetFlags =
    DRM_MODE_ATOMIC_ALLOW_MODESET | DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT;
constexpr uint32_t kFlipFlags = DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT;

// One refresh in whole ms, rounded up; 17 (60 Hz) when the mode does not tell.
int refreshPeriodMs(const KmsMode& mode) {
    const int hz = refreshHz(mode);
    return hz > 0 ? (1000 + hz - 1) / hz : 17;
}
}  // namespace

Result<uint32_t> addFramebuffer(DrmIo& io, int fd, const KmsBufferInfo& b) {
    uint64_t modifiers[4] = {};
    uint32_t flags = 0;
    if (b.modifier != DRM_FORMAT_MOD_INVALID) {
        flags = DRM_MODE_FB_MODIFIERS;
        for (int i = 0; i < b.planeCount; ++i) modifiers[i] = b.modifier;
    }
    uint32_t id = 0;
    int rc = io.addFb2(fd, b.width, b.height, b.format, b.handles, b.pitches, b.offsets,
                       flags ? modifiers : nullptr, flags, &id);
    if (rc < 0 && b.modifier == DRM_FORMAT_MOD_LINEAR) {
        // Drivers without modifier support (no DRM_CAP_ADDFB2_MODIFIERS) take linear
        // buffers without the flag.
        rc = io.addFb2(fd, b.width, b.height, b.format, b.handles, b.pitches, b.offsets, nullptr, 0,
                       &id);
    }
    if (rc < 0)
        return fail("cannot create a framebuffer for a " + std::to_string(b.width) + "x" +
                    std::to_string(b.height) + " buffer: " + errnoText(-rc));
    return id;
}

KmsScanout::KmsScanout(DrmIo& io, int fd, std::string card, const KmsOutput& output,
                       bool allowAtomic)
    : io_(io),
      fd_(fd),
      card_(std::move(card)),
      output_(output),
      allowAtomic_(allowAtomic),
      frameMs_(refreshPeriodMs(output.mode)) {}

KmsScanout::~KmsScanout() {
    if (modeBlob_) io_.destroyBlob(fd_, modeBlob_);
}

Status KmsScanout::init() {
    saved_ = io_.getCrtc(fd_, output_.crtcId, &savedCrtc_) == 0;
    atomic_ = allowAtomic_ && initAtomic();
    return {};
}

bool KmsScanout::initAtomic() {
    if (io_.enableAtomic(fd_) < 0) return false;
    std::vector<KmsPlaneInfo> planes;
    if (io_.planes(fd_, &planes) < 0) return false;
    for (const auto& p : planes)
        if ((p.possibleCrtcs & (1u << output_.crtcIndex)) && p.type == kKmsPlanePrimary) {
            planeId_ = p.id;
            break;
        }
    if (!planeId_) return false;
    const auto plane = [&](const char* n) {
        return io_.propertyId(fd_, planeId_, DRM_MODE_OBJECT_PLANE, n);
    };
    prop_.connCrtcId =
        io_.propertyId(fd_, output_.connectorId, DRM_MODE_OBJECT_CONNECTOR, "CRTC_ID");
    prop_.crtcModeId = io_.propertyId(fd_, output_.crtcId, DRM_MODE_OBJECT_CRTC, "MODE_ID");
    prop_.crtcActive = io_.propertyId(fd_, output_.crtcId, DRM_MODE_OBJECT_CRTC, "ACTIVE");
    prop_.fbId = plane("FB_ID");
    prop_.crtcId = plane("CRTC_ID");
    prop_.srcX = plane("SRC_X");
    prop_.srcY = plane("SRC_Y");
    prop_.srcW = plane("SRC_W");
    prop_.srcH = plane("SRC_H");
    prop_.crtcX = plane("CRTC_X");
    prop_.crtcY = plane("CRTC_Y");
    prop_.crtcW = plane("CRTC_W");
    prop_.crtcH = plane("CRTC_H");
    prop_.inFenceFd = plane("IN_FENCE_FD");  // optional
    for (uint32_t id : {prop_.connCrtcId, prop_.crtcModeId, prop_.crtcActive, prop_.fbId,
                        prop_.crtcId, prop_.srcX, prop_.srcY, prop_.srcW, prop_.srcH, prop_.crtcX,
                        prop_.crtcY, prop_.crtcW, prop_.crtcH})
        if (!id) return false;
    return io_.createModeBlob(fd_, output_.mode, &modeBlob_) == 0;
}

bool KmsScanout::gone() const {
    const int status = io_.connectorStatus(fd_, output_.connectorId);
    return status == 0 || status == -ENODEV;
}

Error KmsScanout::failure(const std::string& what, int rc) const {
    if (rc == -ENODEV) return fail(card_ + " went away");
    const int status = io_.connectorStatus(fd_, output_.connectorId);
    if (status == 0) return fail(output_.connectorName + " was disconnected");
    if (status == -ENODEV) return fail(card_ + " went away");
    if (rc == -EACCES || rc == -EPERM)
        return fail(what + ": " + errnoText(-rc) +
                    " (not DRM master: another process owns the display)");
    return fail(what + ": " + errnoText(-rc));
}

void KmsScanout::fillPlane(KmsAtomicRequest& req, uint32_t fbId, uint32_t x, uint32_t y,
                           const KmsMode& mode) const {
    const uint32_t plane = planeId_;
    const uint32_t w = mode.hdisplay, h = mode.vdisplay;
    req.add(plane, prop_.fbId, fbId);
    req.add(plane, prop_.crtcId, output_.crtcId);
    req.add(plane, prop_.srcX, uint64_t{x} << 16);
    req.add(plane, prop_.srcY, uint64_t{y} << 16);
    req.add(plane, prop_.srcW, uint64_t{w} << 16);
    req.add(plane, prop_.srcH, uint64_t{h} << 16);
    req.add(plane, prop_.crtcX, 0);
    req.add(plane, prop_.crtcY, 0);
    req.add(plane, prop_.crtcW, w);
    req.add(plane, prop_.crtcH, h);
}

Status KmsScanout::modeSetLegacy(uint32_t fbId) {
    if (const int rc =
            io_.setCrtc(fd_, output_.crtcId, fbId, 0, 0, output_.connectorId, &output_.mode);
        rc < 0)
        return failure("cannot set mode " + modeName(output_.mode) + " on " + output_.connectorName,
                       rc);
    modeSet_ = true;
    onScreen_ = fbId;
    return {};
}

Status KmsScanout::modeSetAtomic(uint32_t fbId, int inFenceFd) {
    KmsAtomicRequest req;
    req.add(output_.connectorId, prop_.connCrtcId, output_.crtcId);
    req.add(output_.crtcId, prop_.crtcModeId, modeBlob_);
    req.add(output_.crtcId, prop_.crtcActive, 1);
    fillPlane(req, fbId, 0, 0, output_.mode);
    if (inFenceFd >= 0 && prop_.inFenceFd)
        req.add(planeId_, prop_.inFenceFd, static_cast<uint64_t>(inFenceFd));
    // Non-blocking with an event, so that its completion is waited for with a bound, like
    // a flip; a driver that refuses it gets the legacy path.
    const int64_t start = io_.nowMs();
    const int rc = io_.atomicCommit(fd_, req, kModeSetFlags);
    if (rc == -EINVAL || rc == -EOPNOTSUPP || rc == -ERANGE || rc == -ENOSPC) {
        log(LogLevel::Warn,
            "display kms: %s refused the atomic mode set (%s); using "
            "legacy page flips",
            card_.c_str(), errnoText(-rc).c_str());
        atomic_ = false;
        return modeSetLegacy(fbId);
    }
    if (rc == -EBUSY) return busy(start);  // the next frame tries again
    if (rc < 0)
        return failure("cannot set mode " + modeName(output_.mode) + " on " + output_.connectorName,
                       rc);
    modeSet_ = true;
    inFlight_ = fbId;
    return awaitFlip(fbId, start, "mode set");
}

int KmsScanout::commitFlip(uint32_t fbId, int inFenceFd) {
    if (!atomic_) return io_.pageFlip(fd_, output_.crtcId, fbId);
    KmsAtomicRequest req;
    fillPlane(req, fbId, 0, 0, output_.mode);
    if (inFenceFd >= 0 && prop_.inFenceFd)
        req.add(planeId_, prop_.inFenceFd, static_cast<uint64_t>(inFenceFd));
    return io_.atomicCommit(fd_, req, kFlipFlags);
}

// Another client's commit (not ours) is in flight on the CRTC: the frame is dropped, and
// the display counts as stuck from now until a flip completes.
Status KmsScanout::busy(int64_t nowMs) {
    if (!stuck()) {
        stuckSinceMs_ = nowMs;
        lastTryMs_ = nowMs;
        log(LogLevel::Warn,
            "display kms: %s is busy with another commit; frames on %s are dropped "
            "until it is done",
            card_.c_str(), output_.connectorName.c_str());
    }
    ++dropped_;
    return {};
}

void KmsScanout::reportStuck(const char* what) {
    log(LogLevel::Warn,
        "display kms: no %s completed on %s of %s within %d ms; frames are dropped "
        "until one does (retrying every %d ms)",
        what, output_.connectorName.c_str(), card_.c_str(), kFlipTimeoutMs, kRetryMs);
}

// The flip in flight has completed within timeoutMs: it is on the screen now.
bool KmsScanout::settleInFlight(int timeoutMs) {
    if (io_.waitFlip(fd_, timeoutMs) != 0) return false;
    onScreen_ = inFlight_;
    inFlight_ = 0;
    if (stuck()) {
        log(LogLevel::Warn,
            "display kms: page flips on %s of %s resumed after %lld ms (%ld frames not "
            "shown)",
            output_.connectorName.c_str(), card_.c_str(),
            static_cast<long long>(io_.nowMs() - stuckSinceMs_), dropped_);
        stuckSinceMs_ = -1;
        dropped_ = 0;
    }
    return true;
}

Status KmsScanout::awaitFlip(uint32_t fbId, int64_t startMs, const char* what) {
    inFlight_ = fbId;
    if (settleInFlight(kFlipTimeoutMs)) return {};
    // Still in flight: a device gone or unplugged is an error; a flip that is only late
    // makes the display stuck (reported once), and the caller goes on.
    const int status = io_.connectorStatus(fd_, output_.connectorId);
    if (status == 0) return fail(output_.connectorName + " was disconnected");
    if (status == -ENODEV) return fail(card_ + " went away");
    if (!stuck()) {
        stuckSinceMs_ = startMs;
        reportStuck(what);
    }
    lastTryMs_ = io_.nowMs();
    return {};
}

Status KmsScanout::show(uint32_t fbId, int inFenceFd) {
    if (!modeSet_) return atomic_ ? modeSetAtomic(fbId, inFenceFd) : modeSetLegacy(fbId);
    if (inFlight_ && !settleInFlight(frameMs_)) {
        // Stuck: this frame is dropped, except every kRetryMs a commit is tried; the
        // kernel refuses it (EBUSY) while its flip is pending and takes it when the flip
        // completed but its event was lost.
        const int64_t now = io_.nowMs();
        if (now - lastTryMs_ < kRetryMs) {
            ++dropped_;
            return {};
        }
        lastTryMs_ = now;
        const int rc = commitFlip(fbId, inFenceFd);
        if (rc == -EBUSY) {
            ++dropped_;
            return {};
        }
        if (rc < 0) return failure("page flip on " + output_.connectorName, rc);
        onScreen_ = inFlight_;  // taken: the earlier flip is done
        return awaitFlip(fbId, stuckSinceMs_, "page flip");
    }
    const int64_t start = io_.nowMs();
    const int rc = commitFlip(fbId, inFenceFd);
    if (rc == -EBUSY) return busy(start);
    if (rc < 0)
        return failure((atomic_ ? "atomic commit on " : "page flip on ") + output_.connectorName,
                       rc);
    return awaitFlip(fbId, start, "page flip");
}

void KmsScanout::restoreAtomic() {
    uint32_t blob = 0;
    if (const int rc = io_.createModeBlob(fd_, savedCrtc_.mode, &blob); rc < 0) {
        log(LogLevel::Warn, "display kms: cannot restore the CRTC of %s: %s", card_.c_str(),
            errnoText(-rc).c_str());
        return;
    }
    KmsAtomicRequest req;
    req.add(output_.connectorId, prop_.connCrtcId, output_.crtcId);
    req.add(output_.crtcId, prop_.crtcModeId, blob);
    req.add(output_.crtcId, prop_.crtcActive, 1);
    fillPlane(req, savedCrtc_.fbId, savedCrtc_.x, savedCrtc_.y, savedCrtc_.mode);
    const int rc = io_.atomicCommit(fd_, req, kModeSetFlags);
    if (rc < 0)
        log(LogLevel::Warn, "display kms: cannot restore the CRTC of %s: %s", card_.c_str(),
            errnoText(-rc).c_str());
    else if (io_.waitFlip(fd_, kFlipTimeoutMs) != 0)
        log(LogLevel::Warn, "display kms: restoring the CRTC of %s did not complete within %d ms",
            card_.c_str(), kFlipTimeoutMs);
    io_.destroyBlob(fd_, blob);
}

void KmsScanout::restore() {
    if (!modeSet_) return;
    modeSet_ = false;
    if (inFlight_ && !settleInFlight(kRestoreWaitMs)) {
        log(LogLevel::Warn,
            "display kms: not restoring the CRTC of %s: a page flip on %s has not "
            "completed for %lld ms",
            card_.c_str(), output_.connectorName.c_str(),
            static_cast<long long>(stuck() ? io_.nowMs() - stuckSinceMs_ : kRestoreWaitMs));
        return;
    }
    if (!saved_ || !savedCrtc_.modeValid || !savedCrtc_.fbId)
        return;  // nothing was shown before us: removing our framebuffers turns the CRTC off
    if (atomic_)
        restoreAtomic();  // non-blocking, so a device that stops answering now is bounded too
    else
        io_.setCrtc(fd_, output_.crtcId, savedCrtc_.fbId, savedCrtc_.x, savedCrtc_.y,
                    output_.connectorId, &savedCrtc_.mode);
}

}  // namespace am::hal
