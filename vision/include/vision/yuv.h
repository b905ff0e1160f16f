// The camera image as vision sees it: planar YUV 4:2:0 views (the app converts NV12 and
// YUYV frames into this layout without allocating). y is the grey image every tracker
// stage uses; u and v are half size in both directions and feed the skin model.
#pragma once

#include "core/image.h"

namespace am::vision {

struct YuvView {
    GrayView y;
    GrayView u;  // Cb, (w+1)/2 x (h+1)/2
    GrayView v;  // Cr, (w+1)/2 x (h+1)/2
    int64_t timestampUs = 0;
};

}  // namespace am::vision
