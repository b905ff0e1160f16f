// The backends' entry points, one per folder under hal/src/. The factory in factory.cpp
// picks one by URI scheme; optional ones exist only when their CMake option is on.
#pragma once

#include <memory>

#include "hal/button.h"
#include "hal/camera.h"
#include "hal/display.h"
#include "hal/uri.h"

namespace am::hal {

// Always built: the simulation backends.
Result<std::unique_ptr<Camera>> openFileCamera(const Uri& uri, const CameraConfig& config);
Result<std::unique_ptr<Display>> openHeadlessDisplay(const Uri& uri, const DisplayConfig& config);
Result<std::unique_ptr<Button>> openScriptButton(const Uri& uri, const ButtonConfig& config);

#ifdef AM_HAVE_SYNTHETIC
Result<std::unique_ptr<Camera>> openSyntheticCamera(const Uri& uri, const CameraConfig& config);
#endif
#ifdef AM_HAVE_LIBCAMERA
Result<std::unique_ptr<Camera>> openLibcameraCamera(const Uri& uri, const CameraConfig& config);
#endif
#ifdef AM_HAVE_V4L2
Result<std::unique_ptr<Camera>> openV4l2Camera(const Uri& uri, const CameraConfig& config);
#endif
#ifdef AM_HAVE_KMS
Result<std::unique_ptr<Display>> openKmsDisplay(const Uri& uri, const DisplayConfig& config);
#endif
#ifdef AM_HAVE_GPIOD
Result<std::unique_ptr<Button>> openGpiodButton(const Uri& uri, const ButtonConfig& config);
#endif

}  // namespace am::hal
