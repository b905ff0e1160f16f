#include "kms_scanout.h"

#include <drm_fourcc.h>

#include <cerrno>
#include <cstdio>
#include <system_error>

namespace am::hal {
namespace {
std::string errnoText(int error) {
    return std::generic_category().message(error);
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
    : io_(io), fd_(fd), card_(std::move(card)), output_(output), allowAtomic_(allowAtomic) {}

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

Error KmsScanout::failure(const std::string& what, int rc) const {
    if (rc == -ENODEV) return fail(card_ + " went away");
    const int status = io_.connectorStatus(fd_, output_.connectorId);
    if (status == 0) return fail(output_.connectorName + " was disconnected");
    if (status == -ENODEV) return fail(card_ + " went away");
    if (rc == -EACCES || rc == -EPERM)
        return fail(what + ": " + errnoText(-rc) +
                    " (not DRM master: another process owns the display)");
    if (rc == -ETIMEDOUT)
        return fail("no page flip completed on " + output_.connectorName + " within " +
                    std::to_string(kFlipTimeoutMs) + " ms");
    return fail(what + ": " + errnoText(-rc));
}

Status KmsScanout::showLegacy(uint32_t fbId) {
    if (!modeSet_) {
        if (const int rc =
                io_.setCrtc(fd_, output_.crtcId, fbId, 0, 0, output_.connectorId, &output_.mode);
            rc < 0)
            return failure(
                "cannot set mode " + modeName(output_.mode) + " on " + output_.connectorName, rc);
        modeSet_ = true;
        return {};
    }
    if (const int rc = io_.pageFlip(fd_, output_.crtcId, fbId); rc < 0)
        return failure("page flip on " + output_.connectorName, rc);
    if (const int rc = io_.waitFlip(fd_, kFlipTimeoutMs); rc < 0)
        return failure("waiting for the page flip on " + output_.connectorName, rc);
    return {};
}

Status KmsScanout::showAtomic(uint32_t fbId, int inFenceFd) {
    KmsAtomicRequest req;
    const uint32_t plane = planeId_;
    const uint32_t w = output_.mode.hdisplay, h = output_.mode.vdisplay;
    if (!modeSet_) {
        req.add(output_.connectorId, prop_.connCrtcId, output_.crtcId);
        req.add(output_.crtcId, prop_.crtcModeId, modeBlob_);
        req.add(output_.crtcId, prop_.crtcActive, 1);
    }
    req.add(plane, prop_.fbId, fbId);
    req.add(plane, prop_.crtcId, output_.crtcId);
    req.add(plane, prop_.srcX, 0);
    req.add(plane, prop_.srcY, 0);
    req.add(plane, prop_.srcW, uint64_t{w} << 16);
    req.add(plane, prop_.srcH, uint64_t{h} << 16);
    req.add(plane, prop_.crtcX, 0);
    req.add(plane, prop_.crtcY, 0);
    req.add(plane, prop_.crtcW, w);
    req.add(plane, prop_.crtcH, h);
    if (inFenceFd >= 0 && prop_.inFenceFd)
        req.add(plane, prop_.inFenceFd, static_cast<uint64_t>(inFenceFd));

    if (!modeSet_) {
        // The mode set is a blocking commit; a driver that refuses it gets the legacy path.
        const int rc = io_.atomicCommit(fd_, req, DRM_MODE_ATOMIC_ALLOW_MODESET);
        if (rc == -EINVAL || rc == -EOPNOTSUPP || rc == -ERANGE || rc == -ENOSPC) {
            std::fprintf(stderr,
                         "display kms: %s refused the atomic mode set (%s); using "
                         "legacy page flips\n",
                         card_.c_str(), errnoText(-rc).c_str());
            atomic_ = false;
            return showLegacy(fbId);
        }
        if (rc < 0)
            return failure(
                "cannot set mode " + modeName(output_.mode) + " on " + output_.connectorName, rc);
        modeSet_ = true;
        return {};
    }
    if (const int rc =
            io_.atomicCommit(fd_, req, DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT);
        rc < 0)
        return failure("atomic commit on " + output_.connectorName, rc);
    if (const int rc = io_.waitFlip(fd_, kFlipTimeoutMs); rc < 0)
        return failure("waiting for the page flip on " + output_.connectorName, rc);
    return {};
}

Status KmsScanout::show(uint32_t fbId, int inFenceFd) {
    return atomic_ ? showAtomic(fbId, inFenceFd) : showLegacy(fbId);
}

void KmsScanout::restore() {
    if (!modeSet_) return;
    modeSet_ = false;
    if (saved_ && savedCrtc_.modeValid && savedCrtc_.fbId) {
        io_.setCrtc(fd_, output_.crtcId, savedCrtc_.fbId, savedCrtc_.x, savedCrtc_.y,
                    output_.connectorId, &savedCrtc_.mode);
    }
    // Otherwise nothing was shown before us: removing our framebuffers turns the CRTC off.
}

}  // namespace am::hal
