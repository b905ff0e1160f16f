// Which card, connector, CRTC and mode to drive (kmscube's drm-common): pure choices over
// what the device reports, so they are tested against recorded answers.
#pragma once

#include <string>

#include "core/result.h"
#include "kms_io.h"

namespace am::hal {

struct KmsWanted {
    std::string card;       // "/dev/dri/card1"; empty: the first card with a connected display
    std::string connector;  // "HDMI-A-1"; empty: the first connected one
    std::string mode;       // "1920x1080" or "1920x1080@60"; empty: the preferred mode
};

struct KmsOutput {
    uint32_t connectorId = 0;
    std::string connectorName;
    uint32_t crtcId = 0;
    int crtcIndex = 0;
    KmsMode mode{};
};

// The card that was opened, with its fd (the caller closes it through the DrmIo).
struct KmsCard {
    std::string path;
    int fd = -1;
    KmsResources resources;
    KmsOutput output;
};

// "HDMI-A-1", as the kernel and modetest name connectors.
std::string connectorName(const KmsConnectorInfo& connector);
// "1920x1080@60".
std::string modeName(const KmsMode& mode);
// The refresh rate in Hz (computed from the timings when the driver leaves it out; 0 if
// it cannot be).
int refreshHz(const KmsMode& mode);

// Picks connector, CRTC and mode on one card. Errors name the card and what is missing.
Result<KmsOutput> selectOutput(const KmsResources& resources, const KmsWanted& wanted,
                               const std::string& cardPath);

// Opens the wanted card, or tries each card in turn. Errors are one line without the URI
// prefix, e.g. "cannot open /dev/dri/card0: Permission denied (add the user to group 'video')".
Result<KmsCard> openCard(DrmIo& io, const KmsWanted& wanted);

}  // namespace am::hal
