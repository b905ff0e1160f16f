// A GLES 3 context on Mesa's surfaceless EGL platform: no window system, no display
// hardware; draws into framebuffer objects (llvmpipe on a host, the GPU's driver on a board).
#pragma once

#include <EGL/egl.h>

#include "core/result.h"

namespace am::hal {

class SurfacelessEgl {
public:
    SurfacelessEgl() = default;
    SurfacelessEgl(const SurfacelessEgl&) = delete;
    SurfacelessEgl& operator=(const SurfacelessEgl&) = delete;
    ~SurfacelessEgl() { destroy(); }

    // Creates the context and makes it current on the calling thread.
    Status create();
    void destroy();

private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace am::hal
