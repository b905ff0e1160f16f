// Where the planes of a camera buffer are, for buffers that come as one block or as one
// block per plane (libcamera FrameBuffers may be either). Pure, tested on the host.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/frame.h"

namespace am::hal {

struct PlaneSpan {
    uint8_t* data = nullptr;  // mapped address of the plane's first byte
    size_t length = 0;        // bytes the buffer gives this plane
};

// Points the frame's planes at `spans` (one per plane, or a single span holding all planes
// in order) for an image of this format, size and luma stride (chroma strides follow from
// it: half for I420, equal for NV12). False when the spans are too small for the image.
bool layoutCameraFrame(Frame& frame, PixelFormat format, int width, int height,
                       std::ptrdiff_t stride, const PlaneSpan* spans, int spanCount);

}  // namespace am::hal
