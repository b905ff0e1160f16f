// Device answers for the KMS seam tests: the resources, connectors, encoders, planes and
// properties DRM reports on the devices the mirror meets, as `modetest -c -e -p` shows
// them, trimmed. Written by hand from such listings (this machine has no /dev/dri); the
// ids are of the same shape as the real ones, not the real numbers.
#pragma once

#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "kms/kms_io.h"

namespace am::hal::recorded {

inline KmsMode mode(uint16_t w, uint16_t h, uint32_t hz, bool preferred = false,
                    uint32_t clockKhz = 0) {
    KmsMode m{};
    m.hdisplay = w;
    m.vdisplay = h;
    m.vrefresh = hz;
    m.htotal = static_cast<uint16_t>(w + 280);
    m.vtotal = static_cast<uint16_t>(h + 45);
    m.clock = clockKhz ? clockKhz : static_cast<uint32_t>(double(m.htotal) * m.vtotal * hz / 1000);
    m.type = DRM_MODE_TYPE_DRIVER | (preferred ? DRM_MODE_TYPE_PREFERRED : 0);
    std::snprintf(m.name, sizeof m.name, "%ux%u", w, h);
    return m;
}

struct Card {
    bool kms = true;  // false: a render-only node (v3d), GetResources fails
    KmsResources resources;
    std::vector<KmsPlaneInfo> planes;
    std::map<uint32_t, std::vector<std::string>> properties;  // object id -> names
    std::map<uint32_t, KmsCrtcState> crtcs;                   // what GetCrtc reports
};

// A Raspberry Pi 4 (bookworm, vc4-kms-v3d): card0 is v3d (render only), card1 is vc4 with
// two HDMI connectors, a 4K monitor on the first.
inline std::map<std::string, Card> raspberryPi4() {
    Card v3d;
    v3d.kms = false;
    Card vc4;
    vc4.resources.crtcs = {100, 101, 102, 103, 104};
    vc4.resources.encoders = {{200, 0, 1u << 2}, {201, 0, 1u << 4}};
    KmsConnectorInfo hdmi1{300,
                           DRM_MODE_CONNECTOR_HDMIA,
                           1,
                           true,
                           0,
                           {200},
                           {mode(3840, 2160, 30), mode(1920, 1080, 60, true), mode(1920, 1080, 50),
                            mode(1280, 720, 60), mode(1280, 720, 50), mode(640, 480, 60)}};
    KmsConnectorInfo hdmi2{301, DRM_MODE_CONNECTOR_HDMIA, 2, false, 0, {201}, {}};
    vc4.resources.connectors = {hdmi1, hdmi2};
    vc4.planes = {{400, 1u << 2, kKmsPlanePrimary},
                  {401, 1u << 2, kKmsPlaneOverlay},
                  {402, 1u << 4, kKmsPlanePrimary}};
    const std::vector<std::string> planeProps = {
        "type",  "FB_ID",  "IN_FENCE_FD", "CRTC_ID", "SRC_X",  "SRC_Y",   "SRC_W",
        "SRC_H", "CRTC_X", "CRTC_Y",      "CRTC_W",  "CRTC_H", "rotation"};
    vc4.properties[400] = planeProps;
    vc4.properties[402] = planeProps;
    for (uint32_t crtc : {100u, 101u, 102u, 103u, 104u})
        vc4.properties[crtc] = {"ACTIVE", "MODE_ID", "OUT_FENCE_PTR", "VRR_ENABLED"};
    vc4.properties[300] = {"EDID", "DPMS", "CRTC_ID", "Broadcast RGB"};
    vc4.properties[301] = vc4.properties[300];
    // The console (fbcon) is on HDMI-A-1 through CRTC 102, framebuffer 7.
    vc4.resources.encoders[0].crtcId = 102;
    vc4.resources.connectors[0].encoderId = 200;
    vc4.crtcs[102] = {7, 0, 0, true, mode(1920, 1080, 60, true)};
    return {{"/dev/dri/card0", v3d}, {"/dev/dri/card1", vc4}};
}

// vkms / bochs under qemu: one virtual connector, atomic without render fences.
inline std::map<std::string, Card> virtualGpu() {
    Card c;
    c.resources.crtcs = {40};
    c.resources.encoders = {{41, 0, 1}};
    c.resources.connectors = {{42,
                               DRM_MODE_CONNECTOR_VIRTUAL,
                               1,
                               true,
                               0,
                               {41},
                               {mode(1024, 768, 60, true), mode(800, 600, 60)}}};
    c.planes = {{31, 1, kKmsPlanePrimary}, {32, 1, kKmsPlaneCursor}};
    c.properties[31] = {"type",  "FB_ID", "IN_FENCE_FD", "CRTC_ID", "SRC_X",  "SRC_Y",
                        "SRC_W", "SRC_H", "CRTC_X",      "CRTC_Y",  "CRTC_W", "CRTC_H"};
    c.properties[40] = {"ACTIVE", "MODE_ID", "OUT_FENCE_PTR"};
    c.properties[42] = {"DPMS", "CRTC_ID"};
    return {{"/dev/dri/card0", c}};
}

}  // namespace am::hal::recorded
