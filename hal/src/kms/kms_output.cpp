#include "kms_output.h"

#include <cerrno>
#include <cmath>
#include <cstdio>

namespace am::hal {
namespace {

const char* typeName(uint32_t type) {
    switch (type) {
        case DRM_MODE_CONNECTOR_VGA:
            return "VGA";
        case DRM_MODE_CONNECTOR_DVII:
            return "DVI-I";
        case DRM_MODE_CONNECTOR_DVID:
            return "DVI-D";
        case DRM_MODE_CONNECTOR_DVIA:
            return "DVI-A";
        case DRM_MODE_CONNECTOR_Composite:
            return "Composite";
        case DRM_MODE_CONNECTOR_SVIDEO:
            return "SVIDEO";
        case DRM_MODE_CONNECTOR_LVDS:
            return "LVDS";
        case DRM_MODE_CONNECTOR_Component:
            return "Component";
        case DRM_MODE_CONNECTOR_9PinDIN:
            return "DIN";
        case DRM_MODE_CONNECTOR_DisplayPort:
            return "DP";
        case DRM_MODE_CONNECTOR_HDMIA:
            return "HDMI-A";
        case DRM_MODE_CONNECTOR_HDMIB:
            return "HDMI-B";
        case DRM_MODE_CONNECTOR_TV:
            return "TV";
        case DRM_MODE_CONNECTOR_eDP:
            return "eDP";
        case DRM_MODE_CONNECTOR_VIRTUAL:
            return "Virtual";
        case DRM_MODE_CONNECTOR_DSI:
            return "DSI";
        case DRM_MODE_CONNECTOR_DPI:
            return "DPI";
        case DRM_MODE_CONNECTOR_WRITEBACK:
            return "Writeback";
        default:
            return "Unknown";
    }
}

std::string openFailure(const std::string& path, int error) {
    std::string msg = "cannot open " + path + ": " + errnoText(error);
    if (error == EACCES || error == EPERM) msg += " (add the user to group 'video')";
    if (error == ENOENT) msg += " (no such card; access needs group 'video')";
    return msg;
}

}  // namespace

int refreshHz(const KmsMode& m) {
    if (m.vrefresh) return static_cast<int>(m.vrefresh);
    if (!m.htotal || !m.vtotal) return 0;
    return static_cast<int>(std::lround(m.clock * 1000.0 / (double(m.htotal) * m.vtotal)));
}

std::string connectorName(const KmsConnectorInfo& c) {
    return std::string(typeName(c.type)) + "-" + std::to_string(c.typeId);
}

std::string modeName(const KmsMode& m) {
    return std::to_string(m.hdisplay) + "x" + std::to_string(m.vdisplay) + "@" +
           std::to_string(refreshHz(m));
}

Result<KmsOutput> selectOutput(const KmsResources& res, const KmsWanted& wanted,
                               const std::string& card) {
    const KmsConnectorInfo* conn = nullptr;
    if (!wanted.connector.empty()) {
        std::string list;
        for (const auto& c : res.connectors) {
            list +=
                (list.empty() ? "" : ", ") + connectorName(c) + (c.connected ? " connected" : "");
            if (connectorName(c) == wanted.connector) conn = &c;
        }
        if (!conn)
            return fail(card + " has no connector " + wanted.connector +
                        " (it has: " + (list.empty() ? "none" : list) + ")");
        if (!conn->connected) return fail(wanted.connector + " on " + card + " is not connected");
    } else {
        for (const auto& c : res.connectors)
            if (c.connected && !c.modes.empty()) {
                conn = &c;
                break;
            }
        if (!conn) return fail("no connected display on " + card);
    }
    const std::string name = connectorName(*conn);
    if (conn->modes.empty()) return fail(name + " on " + card + " reports no modes");

    // Mode: the one asked for, else the preferred one, else the first (the kernel lists
    // the preferred mode first on most drivers anyway).
    const KmsMode* mode = nullptr;
    if (!wanted.mode.empty()) {
        unsigned w = 0, h = 0, hz = 0;
        char tail = 0;
        const int n = std::sscanf(wanted.mode.c_str(), "%ux%u@%u%c", &w, &h, &hz, &tail);
        if (n != 2 && n != 3)
            return fail("mode '" + wanted.mode + "' is not WIDTHxHEIGHT or WIDTHxHEIGHT@HZ");
        for (const auto& m : conn->modes) {
            if (m.hdisplay != w || m.vdisplay != h) continue;
            if (n == 3 && refreshHz(m) != static_cast<int>(hz)) continue;
            if (m.flags & DRM_MODE_FLAG_INTERLACE) continue;
            if (!mode || (m.type & DRM_MODE_TYPE_PREFERRED)) mode = &m;
        }
        if (!mode) {
            std::string list;
            for (const auto& m : conn->modes) {
                const std::string s = modeName(m);
                if (list.find(s) == std::string::npos) list += (list.empty() ? "" : " ") + s;
            }
            return fail(name + " on " + card + " has no mode " + wanted.mode + " (it has: " + list +
                        ")");
        }
    } else {
        for (const auto& m : conn->modes)
            if (m.type & DRM_MODE_TYPE_PREFERRED) {
                mode = &m;
                break;
            }
        if (!mode) mode = &conn->modes[0];
    }

    // CRTC: the one already driving this connector (no flicker, no conflict), else the
    // first free one any of its encoders can drive.
    const auto crtcIndex = [&](uint32_t id) {
        for (size_t i = 0; i < res.crtcs.size(); ++i)
            if (res.crtcs[i] == id) return static_cast<int>(i);
        return -1;
    };
    const auto encoder = [&](uint32_t id) -> const KmsEncoderInfo* {
        for (const auto& e : res.encoders)
            if (e.id == id) return &e;
        return nullptr;
    };
    KmsOutput out;
    out.connectorId = conn->id;
    out.connectorName = name;
    out.mode = *mode;
    if (const KmsEncoderInfo* e = encoder(conn->encoderId);
        e && e->crtcId && crtcIndex(e->crtcId) >= 0) {
        out.crtcId = e->crtcId;
        out.crtcIndex = crtcIndex(e->crtcId);
        return out;
    }
    const auto inUse = [&](uint32_t crtc) {
        for (const auto& e : res.encoders)
            if (e.crtcId == crtc) return true;
        return false;
    };
    for (bool allowBusy : {false, true}) {
        for (uint32_t encId : conn->encoders) {
            const KmsEncoderInfo* e = encoder(encId);
            if (!e) continue;
            for (size_t i = 0; i < res.crtcs.size(); ++i) {
                if (!(e->possibleCrtcs & (1u << i))) continue;
                if (!allowBusy && inUse(res.crtcs[i])) continue;
                out.crtcId = res.crtcs[i];
                out.crtcIndex = static_cast<int>(i);
                return out;
            }
        }
    }
    return fail("no CRTC on " + card + " can drive " + name);
}

Result<KmsCard> openCard(DrmIo& io, const KmsWanted& wanted) {
    const auto tryCard = [&](const std::string& path) -> Result<KmsCard> {
        const int fd = io.open(path);
        if (fd < 0) return fail(openFailure(path, -fd));
        KmsCard card;
        card.path = path;
        card.fd = fd;
        if (const int rc = io.resources(fd, &card.resources); rc < 0) {
            io.close(fd);
            return fail(path + " is not a KMS display device (render-only?)");
        }
        auto output = selectOutput(card.resources, wanted, path);
        if (!output) {
            io.close(fd);
            return Error{output.error()};
        }
        card.output = std::move(*output);
        return card;
    };
    if (!wanted.card.empty()) return tryCard(wanted.card);

    std::vector<std::string> cards;
    if (const int rc = io.listCards(&cards); rc < 0 || cards.empty())
        return fail("no DRM device: " +
                    std::string(rc == -ENOENT || rc == 0
                                    ? "/dev/dri does not exist"
                                    : "cannot list /dev/dri: " + errnoText(-rc)) +
                    " (no KMS driver loaded; on a Raspberry Pi: dtoverlay=vc4-kms-v3d; access "
                    "needs group 'video')");
    // The first card with a connected display. Otherwise report the most telling failure:
    // a forbidden card, else a card with displays none of which is connected, else the
    // first card's (all render-only).
    std::string denied, noDisplay, first;
    for (const auto& path : cards) {
        auto card = tryCard(path);
        if (card) return card;
        const std::string& e = card.error();
        if (first.empty()) first = e;
        if (denied.empty() && e.find("(add the user to group") != std::string::npos) denied = e;
        if (noDisplay.empty() && e.find("not a KMS display") == std::string::npos &&
            e.find("(add the user to group") == std::string::npos)
            noDisplay = e;
    }
    return fail(!denied.empty() ? denied : !noDisplay.empty() ? noDisplay : first);
}

}  // namespace am::hal
