// Camera: the source of Frames. One interface for the real backends (libcamera, V4L2) and
// the simulated ones (file clips, synthetic scenes).
//
// Pull model: the capture thread calls capture() in a loop. Frames are handed out as
// FrameRefs into the camera's own buffers; a backend never blocks forever, and reports an
// absent device, a disconnect or the end of a clip as a status, never by throwing.
#pragma once

#include <memory>
#include <string>

#include "core/frame.h"
#include "core/result.h"

namespace am::hal {

struct CameraConfig {
    int width = 640;  // requested size; a clip has its own
    int height = 480;
    int fps = 30;          // requested rate; a clip is paced at its own unless told otherwise
    int bufferCount = 6;   // frames in flight: 2 per ring, 1 per stage, 1 being filled
    std::string truthCsv;  // synthetic camera only: write the exact truth here (--truth-csv)
};

struct CameraInfo {
    std::string name;  // what the log says: device path, camera id, clip path
    int width = 0;
    int height = 0;
    double fps = 0;
    PixelFormat format = PixelFormat::I420;
    long frameCount = -1;  // frames in a clip, -1 for a live camera
    double focalPx = 0;    // focal length in pixels when the camera knows it (the synthetic
                           // one does); 0: unknown, the config's tracker.focal_px is used
};

enum class CaptureStatus {
    Ok,            // `frame` holds a new frame
    Timeout,       // nothing arrived in time (a stalled camera); try again
    Starved,       // every buffer is held downstream (a slow consumer, not the camera):
                   // nothing can arrive until one is released; try again
    EndOfStream,   // a clip ended (and does not loop)
    Disconnected,  // the device went away; stop() then start() again to recover
    Error,         // anything else; error() says what
};

std::string_view toString(CaptureStatus status);

class Camera {
public:
    virtual ~Camera() = default;

    // Opens the device and starts streaming. Fails with one line naming the device and,
    // for a missing or forbidden device, how to get access.
    virtual Status start() = 0;
    // Stops streaming and gives up the device; frames still held stay valid until released.
    virtual void stop() = 0;
    // Waits up to timeoutMs for the next frame.
    virtual CaptureStatus capture(FrameRef& frame, int timeoutMs) = 0;
    virtual CameraInfo info() const = 0;
    // The reason for the last Error or Disconnected.
    virtual std::string error() const = 0;
};

// Opens the camera named by `uri` (ARCHITECTURE.md): libcamera[:ID], v4l2:/dev/videoN,
// file:PATH[?faults], synthetic:SCENARIO.toml[?faults]. A backend that was not built is
// refused with the CMake option that builds it.
Result<std::unique_ptr<Camera>> openCamera(const std::string& uri, const CameraConfig& config);

}  // namespace am::hal
