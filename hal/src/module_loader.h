// Backends built as runtime-loaded modules, so that no executable links their libraries
// (libcamera pulls in liblttng-ust, whose constructor runs in every process that links it).
// A module is a shared object in lib/avatar-mirror/ that exports one C symbol, a
// CameraModule table; it is loaded on first use of its URI scheme and never unloaded.
//
// Where: <directory of the running executable>/../lib/avatar-mirror/, which is
// /usr/lib/avatar-mirror for /usr/bin/avatar-mirror once installed, and
// <build>/lib/avatar-mirror for every program of the build tree (app/, tests/, tools/).
#pragma once

#include <memory>
#include <string>

#include "hal/camera.h"
#include "hal/uri.h"

namespace am::hal {

// Bumped whenever Camera, CameraConfig, Uri or Result change layout: a stale module from
// another build is refused instead of crashing.
inline constexpr int kModuleAbi = 1;

struct CameraModule {
    int abi;
    Result<std::unique_ptr<Camera>> (*open)(const Uri& uri, const CameraConfig& config);
};

// The exported symbol's name, defined by each camera module (AM_HAL_CAMERA_MODULE).
#define AM_HAL_CAMERA_MODULE_SYMBOL "am_hal_camera_module"
#define AM_HAL_CAMERA_MODULE(openFunction)            \
    extern "C" __attribute__((visibility("default"))) \
    const ::am::hal::CameraModule am_hal_camera_module = {::am::hal::kModuleAbi, &(openFunction)}

// The directory modules are loaded from (see above).
std::string moduleDir();

// Opens a camera through module `name` (file `name`.so in moduleDir()); the module is
// loaded once per process. Fails with one line naming the file and the loader's reason.
Result<std::unique_ptr<Camera>> openModuleCamera(const char* name, const Uri& uri,
                                                 const CameraConfig& config);

}  // namespace am::hal
