// The libcamera backend as a runtime-loaded module (see ../module_loader.h): the one
// symbol the module exports.
#include "../module_loader.h"
#include "backends.h"

AM_HAL_CAMERA_MODULE(am::hal::openLibcameraCamera);
