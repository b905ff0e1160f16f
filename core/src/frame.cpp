#include "core/frame.h"

#include <libyuv.h>

#include <cstring>
#include <vector>

namespace am {

std::string_view toString(PixelFormat format) {
    switch (format) {
        case PixelFormat::I420:
            return "I420";
        case PixelFormat::NV12:
            return "NV12";
        case PixelFormat::YUYV:
            return "YUYV";
        case PixelFormat::RGB24:
            return "RGB24";
    }
    return "?";
}

GrayView Frame::luma() const {
    if (format == PixelFormat::YUYV || format == PixelFormat::RGB24 || planeCount == 0) return {};
    return {planes[0].data, width, height, planes[0].stride};
}

size_t frameBytes(PixelFormat format, int width, int height) {
    const size_t w = static_cast<size_t>(width), h = static_cast<size_t>(height);
    const size_t cw = (w + 1) / 2, ch = (h + 1) / 2;
    switch (format) {
        case PixelFormat::I420:
            return w * h + 2 * cw * ch;
        case PixelFormat::NV12:
            return w * h + 2 * cw * ch;
        case PixelFormat::YUYV:
            return 2 * cw * 2 * h;
        case PixelFormat::RGB24:
            return 3 * w * h;
    }
    return 0;
}

void layoutPlanes(Frame& frame, PixelFormat format, int width, int height, uint8_t* memory) {
    const std::ptrdiff_t cw = (width + 1) / 2, ch = (height + 1) / 2;
    frame.format = format;
    frame.width = width;
    frame.height = height;
    frame.planes = {};
    switch (format) {
        case PixelFormat::I420:
            frame.planeCount = 3;
            frame.planes[0] = {memory, width, static_cast<size_t>(width) * height};
            frame.planes[1] = {memory + frame.planes[0].size, cw, static_cast<size_t>(cw * ch)};
            frame.planes[2] = {frame.planes[1].data + frame.planes[1].size, cw,
                               static_cast<size_t>(cw * ch)};
            break;
        case PixelFormat::NV12:
            frame.planeCount = 2;
            frame.planes[0] = {memory, width, static_cast<size_t>(width) * height};
            frame.planes[1] = {memory + frame.planes[0].size, 2 * cw,
                               static_cast<size_t>(2 * cw * ch)};
            break;
        case PixelFormat::YUYV:
            frame.planeCount = 1;
            frame.planes[0] = {memory, 4 * cw, static_cast<size_t>(4 * cw * height)};
            break;
        case PixelFormat::RGB24:
            frame.planeCount = 1;
            frame.planes[0] = {memory, 3 * width, static_cast<size_t>(3 * width) * height};
            break;
    }
}

void extractLuma(const Frame& frame, GrayImage& out) {
    out.resize(frame.width, frame.height);
    if (frame.format == PixelFormat::YUYV) {
        libyuv::YUY2ToY(frame.planes[0].data, static_cast<int>(frame.planes[0].stride), out.data(),
                        static_cast<int>(out.stride()), frame.width, frame.height);
        return;
    }
    if (frame.format == PixelFormat::RGB24) {
        // libyuv's "RAW" is R, G, B in memory order; no direct RAW -> limited-range Y (the
        // luma every YUV format has), so via ARGB one row at a time.
        thread_local std::vector<uint8_t> argb;
        argb.resize(static_cast<size_t>(frame.width) * 4);
        for (int y = 0; y < frame.height; ++y) {
            libyuv::RAWToARGB(frame.planes[0].data + y * frame.planes[0].stride,
                              static_cast<int>(frame.planes[0].stride), argb.data(),
                              frame.width * 4, frame.width, 1);
            libyuv::ARGBToI400(argb.data(), frame.width * 4, out.row(y),
                               static_cast<int>(out.stride()), frame.width, 1);
        }
        return;
    }
    libyuv::CopyPlane(frame.planes[0].data, static_cast<int>(frame.planes[0].stride), out.data(),
                      static_cast<int>(out.stride()), frame.width, frame.height);
}

void frameToRgb(const Frame& frame, RgbImage& out) {
    out.width = frame.width;
    out.height = frame.height;
    out.pixels.resize(static_cast<size_t>(frame.width) * frame.height * 3);
    const int dstStride = frame.width * 3;
    const auto s = [&](int i) { return static_cast<int>(frame.planes[i].stride); };
    // libyuv's "RAW" is R, G, B in memory order.
    switch (frame.format) {
        case PixelFormat::I420:
            libyuv::I420ToRAW(frame.planes[0].data, s(0), frame.planes[1].data, s(1),
                              frame.planes[2].data, s(2), out.pixels.data(), dstStride, frame.width,
                              frame.height);
            break;
        case PixelFormat::NV12:
            libyuv::NV12ToRAW(frame.planes[0].data, s(0), frame.planes[1].data, s(1),
                              out.pixels.data(), dstStride, frame.width, frame.height);
            break;
        case PixelFormat::YUYV: {
            // No direct YUY2 -> RAW in libyuv: go through ARGB, one row at a time so that
            // the scratch stays small.
            thread_local std::vector<uint8_t> argb;
            argb.resize(static_cast<size_t>(frame.width) * 4);
            for (int y = 0; y < frame.height; ++y) {
                libyuv::YUY2ToARGB(frame.planes[0].data + y * frame.planes[0].stride, s(0),
                                   argb.data(), frame.width * 4, frame.width, 1);
                libyuv::ARGBToRAW(argb.data(), frame.width * 4, out.row(y), dstStride, frame.width,
                                  1);
            }
            break;
        }
        case PixelFormat::RGB24:
            libyuv::CopyPlane(frame.planes[0].data, s(0), out.pixels.data(), dstStride,
                              frame.width * 3, frame.height);
            break;
    }
}

void rgbToI420(const RgbImage& rgb, Frame& frame) {
    libyuv::RAWToI420(rgb.pixels.data(), rgb.width * 3, frame.planes[0].data,
                      static_cast<int>(frame.planes[0].stride), frame.planes[1].data,
                      static_cast<int>(frame.planes[1].stride), frame.planes[2].data,
                      static_cast<int>(frame.planes[2].stride), rgb.width, rgb.height);
}

}  // namespace am
