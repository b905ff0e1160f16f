// The frames of a clip as the firmware's camera delivers them (hal::openCamera, so the same
// decoder and pacing), copied into I420 images a test can keep. Header-only: used by the
// integration tests, which link the hal.
#pragma once

#include <cstring>
#include <string>
#include <vector>

#include "hal/camera.h"
#include "vision/skin.h"

namespace am::test {

// Up to maxFrames frames of the camera at `uri` (0: all of them, to the end of the clip).
// On a failure, `error` says why and the frames read so far are returned.
inline std::vector<vision::Yuv420Image> readClip(const std::string& uri, std::string& error,
                                                 size_t maxFrames = 0) {
    std::vector<vision::Yuv420Image> frames;
    auto cam = hal::openCamera(uri, hal::CameraConfig{});
    if (!cam) return error = cam.error(), frames;
    if (auto s = (*cam)->start(); !s) return error = s.error(), frames;
    while (maxFrames == 0 || frames.size() < maxFrames) {
        FrameRef f;
        const hal::CaptureStatus st = (*cam)->capture(f, 5000);
        if (st == hal::CaptureStatus::EndOfStream) break;
        if (st != hal::CaptureStatus::Ok) {
            error = (*cam)->error();
            break;
        }
        if (f->format != PixelFormat::I420) {
            error = "not I420";
            break;
        }
        vision::Yuv420Image img;
        GrayImage* planes[3] = {&img.y, &img.u, &img.v};
        for (size_t p = 0; p < 3; ++p) {
            const int w = p == 0 ? f->width : (f->width + 1) / 2;
            const int h = p == 0 ? f->height : (f->height + 1) / 2;
            *planes[p] = GrayImage(w, h);
            for (int y = 0; y < h; ++y)
                std::memcpy(planes[p]->row(y), f->planes[p].data + y * f->planes[p].stride,
                            static_cast<size_t>(w));
        }
        frames.push_back(std::move(img));
    }
    (*cam)->stop();
    return frames;
}

}  // namespace am::test
