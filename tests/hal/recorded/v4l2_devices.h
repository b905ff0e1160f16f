// Device answers for the V4L2 seam tests: what VIDIOC_QUERYCAP, ENUM_FMT, ENUM_FRAMESIZES
// and ENUM_FRAMEINTERVALS return on devices of the kinds the mirror meets, as
// `v4l2-ctl --all --list-formats-ext` shows them, trimmed to the sizes the tests use.
// Written by hand from such listings, not captured on this machine (it has no V4L2
// device); replace with real captures when the qemu/vivid harness exists.
#pragma once

#include <linux/videodev2.h>

#include <cstdint>
#include <string>
#include <vector>

namespace am::hal::recorded {

struct Interval {
    uint32_t numerator;
    uint32_t denominator;  // 1/30 s is {1, 30}
};
struct FrameSize {
    uint32_t width;
    uint32_t height;
    std::vector<Interval> intervals;
};
struct Format {
    uint32_t fourcc;
    std::vector<FrameSize> sizes;
};
struct Device {
    std::string driver;
    std::string card;
    uint32_t deviceCaps = 0;
    std::vector<Format> formats;
    uint32_t linePadding = 0;  // bytes added to each row by the driver
};

constexpr uint32_t kCaptureCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;

// A Logitech C920-class UVC webcam: YUYV only at low rates for large sizes, MJPEG at 30 fps.
inline Device uvcC920() {
    return {"uvcvideo",
            "HD Pro Webcam C920",
            kCaptureCaps,
            {{V4L2_PIX_FMT_YUYV,
              {{640, 480, {{1, 30}, {1, 24}, {1, 15}}},
               {1280, 720, {{1, 10}, {2, 15}}},
               {1920, 1080, {{1, 5}}}}},
             {V4L2_PIX_FMT_MJPEG,
              {{640, 480, {{1, 30}, {1, 24}, {1, 15}}},
               {1280, 720, {{1, 30}, {1, 24}, {1, 15}}},
               {1920, 1080, {{1, 30}, {1, 24}}}}}}};
}

// A cheap UVC webcam whose raw mode stops at VGA; larger sizes are MJPEG only.
inline Device uvcMjpegOnlyLarge() {
    return {"uvcvideo",
            "USB2.0 Camera",
            kCaptureCaps,
            {{V4L2_PIX_FMT_YUYV, {{320, 240, {{1, 30}}}, {640, 480, {{1, 30}}}}},
             {V4L2_PIX_FMT_MJPEG,
              {{640, 480, {{1, 30}}}, {1280, 720, {{1, 30}}}, {320, 240, {{1, 30}}}}}}};
}

// vivid's webcam input (node_types=0x1): many raw formats, NV12 among them, padded rows.
inline Device vividWebcam() {
    return {"vivid",
            "vivid",
            kCaptureCaps,
            {{V4L2_PIX_FMT_YUYV, {{640, 480, {{1, 30}, {1, 5}}}, {1280, 720, {{1, 5}}}}},
             {V4L2_PIX_FMT_RGB24, {{640, 480, {{1, 30}}}}},
             {V4L2_PIX_FMT_NV12, {{640, 480, {{1, 30}, {1, 5}}}, {1280, 720, {{1, 5}}}}},
             {V4L2_PIX_FMT_YUV420, {{640, 480, {{1, 30}}}}}},
            64};
}

// A Raspberry Pi codec node (bcm2835-codec): memory-to-memory, not a camera.
inline Device rpiCodec() {
    return {"bcm2835-codec",
            "bcm2835-codec-decode",
            V4L2_CAP_VIDEO_M2M_MPLANE | V4L2_CAP_STREAMING,
            {{V4L2_PIX_FMT_H264, {{1920, 1080, {}}}}}};
}

// The Pi's unicam node seen by V4L2 directly: single-planar but raw Bayer only.
inline Device rpiUnicamBayer() {
    return {"unicam",
            "unicam",
            kCaptureCaps | V4L2_CAP_READWRITE,
            {{V4L2_PIX_FMT_SBGGR10P, {{3280, 2464, {}}}}, {V4L2_PIX_FMT_GREY, {{640, 480, {}}}}}};
}

}  // namespace am::hal::recorded
