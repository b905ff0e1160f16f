// The appliance's configuration: one TOML file (config/README.md documents every key),
// read into plain structs. Modules never see the parser: app hands each its struct.
#pragma once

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
    bool inset = true;          // the mirrored camera image beside the avatar
    double insetScale = 0.25;   // its width as a share of the screen's
};

struct ButtonSection {
    std::string uri = "none";
    hal::ButtonConfig device;
};

struct LogSection {
    std::string level = "info";  // error, warn, info, debug
    int statsEveryS = 5;         // a line of per-stage timings every N seconds (0: never)
};

struct Config {
    CameraSection camera;
    DisplaySection display;
    ButtonSection button;
    LogSection log;
};

// One configuration key: where it lives, its type and range, and what it means. The loader,
// --print-config and the documentation test all walk this list, so they cannot disagree.
struct ConfigField {
    const char* table;
    const char* key;
    std::variant<std::string*, int*, double*, bool*> target;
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

// The effective configuration as TOML, every key, in the order of configFields().
std::string printConfig(const Config& config);

}  // namespace am::app
