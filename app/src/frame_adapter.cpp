#include "app/frame_adapter.h"

#include <libyuv.h>

namespace am::app {

vision::YuvView FrameAdapter::adapt(const Frame& f) {
    const int cw = (f.width + 1) / 2, ch = (f.height + 1) / 2;
    const auto stride = [&](int i) { return static_cast<int>(f.planes[i].stride); };
    vision::YuvView view;
    view.timestampUs = f.timestampUs;
    switch (f.format) {
        case PixelFormat::I420:
            view.y = {f.planes[0].data, f.width, f.height, f.planes[0].stride};
            view.u = {f.planes[1].data, cw, ch, f.planes[1].stride};
            view.v = {f.planes[2].data, cw, ch, f.planes[2].stride};
            break;
        case PixelFormat::NV12:
            u_.resize(cw, ch);
            v_.resize(cw, ch);
            libyuv::SplitUVPlane(f.planes[1].data, stride(1), u_.data(),
                                 static_cast<int>(u_.stride()), v_.data(),
                                 static_cast<int>(v_.stride()), cw, ch);
            view.y = {f.planes[0].data, f.width, f.height, f.planes[0].stride};
            view.u = u_.view();
            view.v = v_.view();
            break;
        case PixelFormat::YUYV:
        case PixelFormat::RGB24: {
            // Packed formats: one conversion to the tracker's 4:2:0. RGB24 comes from a
            // sensor without an ISP (vimc), converted as BT.601 limited range like the YUV
            // cameras deliver; libyuv's "RAW" is R, G, B in memory.
            y_.resize(f.width, f.height);
            u_.resize(cw, ch);
            v_.resize(cw, ch);
            const auto convert =
                f.format == PixelFormat::YUYV ? libyuv::YUY2ToI420 : libyuv::RAWToI420;
            convert(f.planes[0].data, stride(0), y_.data(), static_cast<int>(y_.stride()),
                    u_.data(), static_cast<int>(u_.stride()), v_.data(),
                    static_cast<int>(v_.stride()), f.width, f.height);
            view.y = y_.view();
            view.u = u_.view();
            view.v = v_.view();
            break;
        }
    }
    return view;
}

}  // namespace am::app
