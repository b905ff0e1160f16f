// Display: owns the EGL display, context and surface; the renderer draws with GLES into
// framebuffer() on the thread that called start(), then calls present().
#pragma once

#include <memory>
#include <string>

#include "core/result.h"

namespace am::hal {

struct DisplayConfig {
    int width = 640;  // headless render size; KMS takes the mode's size
    int height = 480;
    int fps = 30;            // headless: the frame rate written into out.y4m
    int snapshotEvery = 30;  // headless: a PNG every N frames (0: none)
    int samples = 4;         // multisampling where the platform offers it (0: off)
};

class Display {
public:
    virtual ~Display() = default;

    // Creates the EGL context and makes it current on the calling thread.
    virtual Status start() = 0;
    virtual void stop() = 0;
    virtual int width() const = 0;
    virtual int height() const = 0;
    // The GL framebuffer to draw the next frame into (0: the window surface).
    virtual unsigned framebuffer() const = 0;
    // Shows (or writes) the frame drawn since the last present(). Blocks for vsync where the
    // display has one.
    virtual Status present() = 0;
    // True where present() waits for the display's refresh (KMS): the renderer then keeps
    // drawing (the idle avatar breathes) between camera frames. Headless displays draw
    // exactly one picture per tracked frame.
    virtual bool vsync() const { return false; }
    // False for `none`: nothing is drawn.
    virtual bool drawable() const { return true; }
    // After a present() that failed: true when the display went away (the screen
    // unplugged, the device removed) and may come back, so the caller stops it and tries
    // start() again later; false for a failure that would only repeat (an output that
    // cannot be written).
    virtual bool lost() const { return false; }
};

// headless:DIR, kms[:CONNECTOR], none.
Result<std::unique_ptr<Display>> openDisplay(const std::string& uri, const DisplayConfig& config);

}  // namespace am::hal
