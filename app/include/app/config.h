// The appliance's configuration: one TOML file (config/README.md documents every key),
// read into plain structs. Modules never see the parser: app hands each its struct.
#pragma once

#include <array>
#include <string>
#include <variant>
#include <vector>

#include "core/result.h"
#include "hal/button.h"
#include "hal/camera.h"
#include "hal/display.h"

namespace am::app {

struct CameraSection {
    std::string uri = "libcamera";
    hal::CameraConfig device;
    int timeoutMs = 2000;       // no frame for this long: a stall, the camera is restarted
    int restartDelayMs = 1000;  // between attempts to reopen a lost camera
};

struct DisplaySection {
    std::string uri = "kms";
    hal::DisplayConfig device;
    bool inset = true;         // the mirrored camera image beside the avatar
    double insetScale = 0.25;  // its width as a share of the screen's
};

struct ButtonSection {
    std::string uri = "none";
    hal::ButtonConfig device;
};

struct TrackerSection {
    int detectEvery = 3;       // in SEARCH, the detector runs on every Nth frame
    double focalPx = 500;      // camera focal length in pixels
    double headRadiusMm = 80;  // cylinder radius of the head model
    int eigenCount = 10;       // eigenfaces used to verify a face candidate
};

// The feature points' smoothing (a One Euro filter on each point's dv, feature_tracker.h).
struct FeaturesSection {
    bool smoothing = true;
    double minCutoffHz = 1.0;  // cutoff of a still point
    double beta = 0.3;         // cutoff rise per mm/s of the point's speed
    double dCutoffHz = 1.0;    // cutoff of the speed estimate
};

using Colour = std::array<double, 3>;  // r, g, b in 0..1

struct AvatarSection {
    std::string scene = "avatar";  // "avatar", or "camera": the mirrored camera image only
    Colour skin{0.86, 0.67, 0.55};
    Colour hair{0.23, 0.14, 0.08};
    Colour eyes{0.25, 0.42, 0.55};
    Colour lips{0.72, 0.38, 0.38};
    Colour background{0.10, 0.12, 0.16};
    bool mirror = true;           // the avatar moves as the visitor's mirror image
    double expressionGain = 1.0;  // scales every feature's displacement
    double blinkIntervalS = 4.0;  // idle blinking (0: none)
    double breathPeriodS = 4.5;   // idle breathing (0: none)
    std::string model;  // a prepared avatar (avatar-tool prepare-avatar); empty: the built-in head
};

struct LogSection {
    std::string level = "info";  // error, warn, info, debug
    int statsEveryS = 5;         // a line of per-stage timings every N seconds (0: never)
    std::string status;          // the status file for technicians (empty: none), status.h
};

struct Config {
    CameraSection camera;
    DisplaySection display;
    ButtonSection button;
    TrackerSection tracker;
    FeaturesSection features;
    AvatarSection avatar;
    LogSection log;
    std::string assetsDir;  // empty: the installed assets, else the source tree's
};

// One configuration key: where it lives, its type and range, and what it means. The loader,
// --print-config and the documentation test all walk this list, so they cannot disagree.
struct ConfigField {
    const char* table;
    const char* key;
    std::variant<std::string*, int*, double*, bool*, Colour*> target;
    double min = 0;
    double max = 0;
    std::vector<std::string> choices;  // for strings with a fixed set of values
    const char* doc = "";
};
std::vector<ConfigField> configFields(Config& config);

// Reads a TOML file over `config` (keys not in the file keep their value). Errors name the
// file, the key and the reason: unknown keys, wrong types and out-of-range values.
Status loadConfigFile(const std::string& path, Config& config);
Status parseConfig(std::string_view text, const std::string& sourceName, Config& config);

// The keys ("table.key") whose values differ between a and b, in the order of configFields().
std::vector<std::string> changedKeys(const Config& a, const Config& b);

// The effective configuration as TOML, every key, in the order of configFields().
std::string printConfig(const Config& config);

// The folder of the trained assets and the avatar: config's assets_dir, else the installed
// one if it exists, else the source tree's (running from a build tree).
std::string resolveAssetsDir(const Config& config);

}  // namespace am::app
