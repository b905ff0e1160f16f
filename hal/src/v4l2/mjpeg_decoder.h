// MJPEG to I420 with libjpeg-turbo, for USB webcams that offer only MJPEG at the wanted
// size or rate. The decoder is configured once for a size; decode() then writes straight
// into a frame slot (4:2:0 JPEGs) or through a preallocated scratch image (4:2:2, 4:4:4,
// grey, converted with libyuv), so a running camera allocates nothing of its own per frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/result.h"

namespace am::hal {

class MjpegDecoder {
public:
    MjpegDecoder();
    ~MjpegDecoder();
    MjpegDecoder(const MjpegDecoder&) = delete;
    MjpegDecoder& operator=(const MjpegDecoder&) = delete;

    bool isValid() const { return handle_ != nullptr; }
    void configure(int width, int height);

    // Decodes one JPEG of the configured size into `out`, an I420 frame of that size.
    // A JPEG that decodes with a warning (truncated, a few damaged blocks) is a success
    // with *damaged set; anything undecodable is an error naming the reason.
    Status decode(const uint8_t* jpeg, size_t size, Frame& out, bool* damaged);

private:
    void* handle_ = nullptr;  // tjhandle
    int width_ = 0;
    int height_ = 0;
    std::vector<uint8_t> scratch_;  // room for one 4:4:4 image
};

}  // namespace am::hal
