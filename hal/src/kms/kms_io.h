// The seam under the KMS display: the DRM calls the backend makes, as plain values. The
// real DrmIo forwards to libdrm (kms_io.cpp); tests answer from recorded devices, so card,
// connector, CRTC and mode selection, framebuffer creation, the legacy and atomic flip
// sequences and the error paths run on a host without /dev/dri. GBM and EGL sit above the
// seam, in kms_display.cpp.
//
// Calls return 0 (or an id / fd) on success and -errno on failure.
#pragma once

// The kernel's uAPI header (libdrm ships it) rather than xf86drmMode.h, so that tests
// compile without libdrm's include directory.
#include <libdrm/drm_mode.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace am::hal {

// A display mode as the kernel describes it (the same layout as libdrm's drmModeModeInfo).
using KmsMode = drm_mode_modeinfo;

// Plane types, as the "type" property reports them (libdrm's DRM_PLANE_TYPE_*).
inline constexpr uint64_t kKmsPlaneOverlay = 0;
inline constexpr uint64_t kKmsPlanePrimary = 1;
inline constexpr uint64_t kKmsPlaneCursor = 2;

struct KmsConnectorInfo {
    uint32_t id = 0;
    uint32_t type = 0;    // DRM_MODE_CONNECTOR_*
    uint32_t typeId = 0;  // HDMI-A-<typeId>
    bool connected = false;
    uint32_t encoderId = 0;  // the encoder in use now, 0 if none
    std::vector<uint32_t> encoders;
    std::vector<KmsMode> modes;
};

struct KmsEncoderInfo {
    uint32_t id = 0;
    uint32_t crtcId = 0;         // the CRTC in use now, 0 if none
    uint32_t possibleCrtcs = 0;  // bit i: resources.crtcs[i]
};

struct KmsResources {
    std::vector<uint32_t> crtcs;
    std::vector<KmsConnectorInfo> connectors;
    std::vector<KmsEncoderInfo> encoders;
};

struct KmsCrtcState {
    uint32_t fbId = 0;
    uint32_t x = 0;
    uint32_t y = 0;
    bool modeValid = false;
    KmsMode mode{};
};

struct KmsPlaneInfo {
    uint32_t id = 0;
    uint32_t possibleCrtcs = 0;
    uint64_t type = 0;  // DRM_PLANE_TYPE_*
};

// An atomic request: (object, property, value) triples, fixed capacity (no allocation).
struct KmsAtomicRequest {
    struct Item {
        uint32_t object;
        uint32_t property;
        uint64_t value;
    };
    std::array<Item, 24> items{};
    int count = 0;
    bool add(uint32_t object, uint32_t property, uint64_t value) {
        if (count == static_cast<int>(items.size()) || property == 0) return false;
        items[count++] = {object, property, value};
        return true;
    }
    // The value set for a property, for tests; ~0 when absent.
    uint64_t valueOf(uint32_t object, uint32_t property) const {
        for (int i = 0; i < count; ++i)
            if (items[i].object == object && items[i].property == property) return items[i].value;
        return ~uint64_t{0};
    }
};

class DrmIo {
public:
    virtual ~DrmIo() = default;

    // The primary nodes /dev/dri/cardN, sorted; -ENOENT without /dev/dri.
    virtual int listCards(std::vector<std::string>* paths) = 0;
    virtual int open(const std::string& path) = 0;  // fd or -errno
    virtual void close(int fd) = 0;
    virtual bool isMaster(int fd) = 0;

    // -EOPNOTSUPP (or another error) for render-only nodes without KMS.
    virtual int resources(int fd, KmsResources* out) = 0;
    // 1 connected, 0 not, -errno. Does not force a probe.
    virtual int connectorStatus(int fd, uint32_t connectorId) = 0;
    virtual int getCrtc(int fd, uint32_t crtcId, KmsCrtcState* out) = 0;
    // A mode set on one connector; fbId 0 with mode nullptr turns the CRTC off.
    virtual int setCrtc(int fd, uint32_t crtcId, uint32_t fbId, uint32_t x, uint32_t y,
                        uint32_t connectorId, const KmsMode* mode) = 0;

    virtual int addFb2(int fd, uint32_t width, uint32_t height, uint32_t format,
                       const uint32_t handles[4], const uint32_t pitches[4],
                       const uint32_t offsets[4], const uint64_t modifiers[4], uint32_t flags,
                       uint32_t* fbId) = 0;
    virtual void rmFb(int fd, uint32_t fbId) = 0;

    // Legacy flip with DRM_MODE_PAGE_FLIP_EVENT.
    virtual int pageFlip(int fd, uint32_t crtcId, uint32_t fbId) = 0;
    // Waits at most timeoutMs (0: only looks) for the flip event of the last pageFlip /
    // event-requesting commit: 0 when it has come (or none is outstanding), -ETIMEDOUT.
    virtual int waitFlip(int fd, int timeoutMs) = 0;
    // The monotonic clock, in ms, that the display's waits are measured against.
    virtual int64_t nowMs() = 0;

    // Atomic: 0 when the driver takes DRM_CLIENT_CAP_ATOMIC (universal planes included).
    virtual int enableAtomic(int fd) = 0;
    virtual int planes(int fd, std::vector<KmsPlaneInfo>* out) = 0;
    // The id of the named property of an object (DRM_MODE_OBJECT_*), 0 when it has none.
    virtual uint32_t propertyId(int fd, uint32_t objectId, uint32_t objectType,
                                const char* name) = 0;
    virtual int createModeBlob(int fd, const KmsMode& mode, uint32_t* blobId) = 0;
    virtual void destroyBlob(int fd, uint32_t blobId) = 0;
    virtual int atomicCommit(int fd, const KmsAtomicRequest& request, uint32_t flags) = 0;
};

// libdrm. One instance for the process.
DrmIo& libdrmIo();

}  // namespace am::hal
