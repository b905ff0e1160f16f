// From a camera Frame to the planar 4:2:0 views vision and render take. I420 frames are
// viewed in place (zero copy); NV12 chroma is split and YUYV converted into buffers that
// this object owns and reuses, so nothing is allocated per frame once the size is known.
#pragma once

#include "core/frame.h"
#include "vision/yuv.h"

namespace am::app {

class FrameAdapter {
public:
    vision::YuvView adapt(const Frame& frame);

private:
    GrayImage y_, u_, v_;
};

}  // namespace am::app
