#include "frame_layout.h"

namespace am::hal {

bool layoutCameraFrame(Frame& frame, PixelFormat format, int width, int height,
                       std::ptrdiff_t stride, const PlaneSpan* spans, int spanCount) {
    if (spanCount < 1 || width <= 0 || height <= 0) return false;
    const size_t h = static_cast<size_t>(height), ch = (h + 1) / 2;
    const size_t s = static_cast<size_t>(stride);
    int planes = 1;
    size_t sizes[3] = {s * h, 0, 0};
    std::ptrdiff_t strides[3] = {stride, 0, 0};
    switch (format) {
        case PixelFormat::I420:
            planes = 3;
            sizes[1] = sizes[2] = (s / 2) * ch;
            strides[1] = strides[2] = stride / 2;
            if (s < static_cast<size_t>(width)) return false;
            break;
        case PixelFormat::NV12:
            planes = 2;
            sizes[1] = s * ch;
            strides[1] = stride;
            if (s < static_cast<size_t>(width)) return false;
            break;
        case PixelFormat::YUYV:
            if (s < 2 * static_cast<size_t>(width)) return false;
            break;
        case PixelFormat::RGB24:
            if (s < 3 * static_cast<size_t>(width)) return false;
            break;
    }
    frame.format = format;
    frame.width = width;
    frame.height = height;
    frame.planes = {};
    frame.planeCount = planes;
    if (spanCount >= planes) {
        for (int i = 0; i < planes; ++i) {
            if (!spans[i].data || spans[i].length < sizes[i]) return false;
            frame.planes[i] = {spans[i].data, strides[i], sizes[i]};
        }
        return true;
    }
    // One block: the planes follow each other.
    size_t offset = 0;
    for (int i = 0; i < planes; ++i) {
        if (!spans[0].data || offset + sizes[i] > spans[0].length) return false;
        frame.planes[i] = {spans[0].data + offset, strides[i], sizes[i]};
        offset += sizes[i];
    }
    return true;
}

}  // namespace am::hal
