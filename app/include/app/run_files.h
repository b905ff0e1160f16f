// The files one run reads and writes, checked before any is opened: an output that is
// also an input (a --track-csv naming the clip would overwrite it) or another output (two
// writers would interleave their rows in one file) is refused.
#pragma once

#include <string>

#include "app/config.h"
#include "core/result.h"

namespace am::app {

// Inputs: the configuration file, the file camera's clip or folder, the synthetic camera's
// scenario. Outputs: the track CSV, the truth CSV, the headless display's folder (out.y4m
// and the snapshots) and the status file. Files that exist are compared by device and
// inode, others by their normalised absolute path. One line naming both when two are one.
Status checkRunFiles(const Config& config, const std::string& configPath,
                     const std::string& trackCsv);

}  // namespace am::app
