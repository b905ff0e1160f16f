// The command line of avatar-mirror (ARCHITECTURE.md).
#pragma once

#include <optional>
#include <string>

#include "core/result.h"

namespace am::app {

struct Options {
    std::optional<std::string> configPath;
    std::optional<std::string> camera;
    std::optional<std::string> display;
    std::optional<std::string> button;
    long frames = 0;  // 0: until the clip ends or the process is stopped
    std::optional<std::string> trackCsv;
    std::optional<std::string> truthCsv;  // the synthetic camera's truth, same columns
    bool printConfig = false;
    bool status = false;  // print the status file ([log] status of the configuration) and exit
    bool help = false;
    bool version = false;
};

Result<Options> parseOptions(int argc, const char* const* argv);
const char* usageText();

}  // namespace am::app
