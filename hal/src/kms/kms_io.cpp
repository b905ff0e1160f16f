#include "kms_io.h"

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <time.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace am::hal {
namespace {

static_assert(sizeof(KmsMode) == sizeof(drmModeModeInfo), "mode layouts differ");
static_assert(DRM_PLANE_TYPE_PRIMARY == kKmsPlanePrimary &&
              DRM_PLANE_TYPE_CURSOR == kKmsPlaneCursor);

KmsMode toKms(const drmModeModeInfo& m) {
    KmsMode k;
    std::memcpy(&k, &m, sizeof k);
    return k;
}
drmModeModeInfo toDrm(const KmsMode& k) {
    drmModeModeInfo m;
    std::memcpy(&m, &k, sizeof m);
    return m;
}

int err(int rc) {
    return rc < 0 ? (errno ? -errno : rc) : rc;
}

class LibdrmIo final : public DrmIo {
public:
    int listCards(std::vector<std::string>* paths) override {
        paths->clear();
        DIR* dir = opendir("/dev/dri");
        if (!dir) return -errno;
        while (dirent* e = readdir(dir)) {
            const char* n = e->d_name;
            if (std::strncmp(n, "card", 4) == 0 && n[4] >= '0' && n[4] <= '9')
                paths->push_back(std::string("/dev/dri/") + n);
        }
        closedir(dir);
        std::sort(paths->begin(), paths->end(), [](const std::string& a, const std::string& b) {
            return a.size() != b.size() ? a.size() < b.size() : a < b;  // card2 before card10
        });
        return 0;
    }
    int open(const std::string& path) override {
        const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
        return fd < 0 ? -errno : fd;
    }
    void close(int fd) override { ::close(fd); }
    bool isMaster(int fd) override { return drmIsMaster(fd) != 0; }

    int resources(int fd, KmsResources* out) override {
        errno = 0;
        drmModeRes* res = drmModeGetResources(fd);
        if (!res) return errno ? -errno : -EOPNOTSUPP;
        *out = {};
        out->crtcs.assign(res->crtcs, res->crtcs + res->count_crtcs);
        for (int i = 0; i < res->count_encoders; ++i) {
            if (drmModeEncoder* e = drmModeGetEncoder(fd, res->encoders[i])) {
                out->encoders.push_back({e->encoder_id, e->crtc_id, e->possible_crtcs});
                drmModeFreeEncoder(e);
            }
        }
        for (int i = 0; i < res->count_connectors; ++i) {
            drmModeConnector* c = drmModeGetConnector(fd, res->connectors[i]);
            if (!c) continue;
            KmsConnectorInfo info;
            info.id = c->connector_id;
            info.type = c->connector_type;
            info.typeId = c->connector_type_id;
            info.connected = c->connection == DRM_MODE_CONNECTED;
            info.encoderId = c->encoder_id;
            info.encoders.assign(c->encoders, c->encoders + c->count_encoders);
            for (int m = 0; m < c->count_modes; ++m) info.modes.push_back(toKms(c->modes[m]));
            out->connectors.push_back(std::move(info));
            drmModeFreeConnector(c);
        }
        drmModeFreeResources(res);
        return 0;
    }
    int connectorStatus(int fd, uint32_t connectorId) override {
        errno = 0;
        drmModeConnector* c = drmModeGetConnectorCurrent(fd, connectorId);
        if (!c) return errno ? -errno : -ENODEV;
        const int connected = c->connection == DRM_MODE_CONNECTED ? 1 : 0;
        drmModeFreeConnector(c);
        return connected;
    }
    int getCrtc(int fd, uint32_t crtcId, KmsCrtcState* out) override {
        errno = 0;
        drmModeCrtc* c = drmModeGetCrtc(fd, crtcId);
        if (!c) return errno ? -errno : -ENODEV;
        out->fbId = c->buffer_id;
        out->x = c->x;
        out->y = c->y;
        out->modeValid = c->mode_valid != 0;
        out->mode = toKms(c->mode);
        drmModeFreeCrtc(c);
        return 0;
    }
    int setCrtc(int fd, uint32_t crtcId, uint32_t fbId, uint32_t x, uint32_t y,
                uint32_t connectorId, const KmsMode* mode) override {
        uint32_t conn = connectorId;
        drmModeModeInfo m = mode ? toDrm(*mode) : drmModeModeInfo{};
        return err(drmModeSetCrtc(fd, crtcId, fbId, x, y, mode ? &conn : nullptr, mode ? 1 : 0,
                                  mode ? &m : nullptr));
    }
    int addFb2(int fd, uint32_t width, uint32_t height, uint32_t format, const uint32_t handles[4],
               const uint32_t pitches[4], const uint32_t offsets[4], const uint64_t modifiers[4],
               uint32_t flags, uint32_t* fbId) override {
        if (flags & DRM_MODE_FB_MODIFIERS)
            return err(drmModeAddFB2WithModifiers(fd, width, height, format, handles, pitches,
                                                  offsets, modifiers, fbId, flags));
        return err(
            drmModeAddFB2(fd, width, height, format, handles, pitches, offsets, fbId, flags));
    }
    void rmFb(int fd, uint32_t fbId) override { drmModeRmFB(fd, fbId); }

    int pageFlip(int fd, uint32_t crtcId, uint32_t fbId) override {
        flipPending_ = true;
        const int rc = err(drmModePageFlip(fd, crtcId, fbId, DRM_MODE_PAGE_FLIP_EVENT, this));
        if (rc < 0) flipPending_ = false;
        return rc;
    }
    int waitFlip(int fd, int timeoutMs) override {
        drmEventContext ctx{};
        ctx.version = 2;
        ctx.page_flip_handler = [](int, unsigned, unsigned, unsigned, void* data) {
            static_cast<LibdrmIo*>(data)->flipPending_ = false;
        };
        // One deadline for the whole wait: a signal or another event does not restart it.
        const int64_t deadline = nowMs() + timeoutMs;
        while (flipPending_) {
            pollfd p{fd, POLLIN, 0};
            const int64_t left = std::max<int64_t>(0, deadline - nowMs());
            const int rc = ::poll(&p, 1, static_cast<int>(left));
            if (rc < 0 && errno == EINTR) continue;
            if (rc < 0) return -errno;
            if (rc == 0) return -ETIMEDOUT;
            if (p.revents & (POLLERR | POLLHUP)) return -ENODEV;
            if (drmHandleEvent(fd, &ctx) != 0) return errno ? -errno : -EIO;
        }
        return 0;
    }

    int64_t nowMs() override {
        timespec ts{};
        clock_gettime(CLOCK_MONOTONIC, &ts);
        return int64_t{ts.tv_sec} * 1000 + ts.tv_nsec / 1000000;
    }

    int enableAtomic(int fd) override {
        if (drmSetClientCap(fd, DRM_CLIENT_CAP_UNIVERSAL_PLANES, 1) != 0) return -errno;
        if (drmSetClientCap(fd, DRM_CLIENT_CAP_ATOMIC, 1) != 0) return -errno;
        return 0;
    }
    int planes(int fd, std::vector<KmsPlaneInfo>* out) override {
        out->clear();
        drmModePlaneRes* res = drmModeGetPlaneResources(fd);
        if (!res) return -errno;
        for (uint32_t i = 0; i < res->count_planes; ++i) {
            drmModePlane* p = drmModeGetPlane(fd, res->planes[i]);
            if (!p) continue;
            KmsPlaneInfo info{p->plane_id, p->possible_crtcs, 0};
            if (drmModeObjectProperties* props =
                    drmModeObjectGetProperties(fd, p->plane_id, DRM_MODE_OBJECT_PLANE)) {
                for (uint32_t j = 0; j < props->count_props; ++j) {
                    drmModePropertyRes* prop = drmModeGetProperty(fd, props->props[j]);
                    if (prop && std::strcmp(prop->name, "type") == 0)
                        info.type = props->prop_values[j];
                    drmModeFreeProperty(prop);
                }
                drmModeFreeObjectProperties(props);
            }
            out->push_back(info);
            drmModeFreePlane(p);
        }
        drmModeFreePlaneResources(res);
        return 0;
    }
    uint32_t propertyId(int fd, uint32_t objectId, uint32_t objectType, const char* name) override {
        uint32_t id = 0;
        drmModeObjectProperties* props = drmModeObjectGetProperties(fd, objectId, objectType);
        if (!props) return 0;
        for (uint32_t j = 0; j < props->count_props && id == 0; ++j) {
            drmModePropertyRes* prop = drmModeGetProperty(fd, props->props[j]);
            if (prop && std::strcmp(prop->name, name) == 0) id = prop->prop_id;
            drmModeFreeProperty(prop);
        }
        drmModeFreeObjectProperties(props);
        return id;
    }
    int createModeBlob(int fd, const KmsMode& mode, uint32_t* blobId) override {
        return err(drmModeCreatePropertyBlob(fd, &mode, sizeof mode, blobId));
    }
    void destroyBlob(int fd, uint32_t blobId) override { drmModeDestroyPropertyBlob(fd, blobId); }
    int atomicCommit(int fd, const KmsAtomicRequest& request, uint32_t flags) override {
        // One request reused (rewound) for every commit: no allocation per frame once
        // it has grown to the largest request.
        if (!req_) req_ = drmModeAtomicAlloc();
        if (!req_) return -ENOMEM;
        drmModeAtomicReq* req = req_;
        drmModeAtomicSetCursor(req, 0);
        for (int i = 0; i < request.count; ++i) {
            const auto& it = request.items[i];
            if (drmModeAtomicAddProperty(req, it.object, it.property, it.value) < 0) return -EINVAL;
        }
        if (flags & DRM_MODE_PAGE_FLIP_EVENT) flipPending_ = true;
        const int rc = err(drmModeAtomicCommit(fd, req, flags, this));
        if (rc < 0) flipPending_ = false;
        return rc;
    }

private:
    bool flipPending_ = false;         // one display per process
    drmModeAtomicReq* req_ = nullptr;  // kept for the process's lifetime
};

}  // namespace

DrmIo& libdrmIo() {
    static LibdrmIo io;
    return io;
}

}  // namespace am::hal
