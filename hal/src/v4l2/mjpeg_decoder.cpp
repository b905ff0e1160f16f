#include "mjpeg_decoder.h"

#include <libyuv.h>
#include <turbojpeg.h>

namespace am::hal {

MjpegDecoder::MjpegDecoder() : handle_(tjInitDecompress()) {}

MjpegDecoder::~MjpegDecoder() {
    if (handle_) tjDestroy(static_cast<tjhandle>(handle_));
}

void MjpegDecoder::configure(int width, int height) {
    width_ = width;
    height_ = height;
    scratch_.resize(static_cast<size_t>(width) * height * 3);
}

Status MjpegDecoder::decode(const uint8_t* jpeg, size_t size, Frame& out, bool* damaged) {
    *damaged = false;
    auto* tj = static_cast<tjhandle>(handle_);
    if (size < 4 || jpeg[0] != 0xff || jpeg[1] != 0xd8) return fail("not a JPEG image");
    int w = 0, h = 0, subsamp = 0, colorspace = 0;
    if (tjDecompressHeader3(tj, jpeg, static_cast<unsigned long>(size), &w, &h, &subsamp,
                            &colorspace) != 0)
        return fail(std::string("bad JPEG header: ") + tjGetErrorStr2(tj));
    if (w != width_ || h != height_)
        return fail("JPEG is " + std::to_string(w) + "x" + std::to_string(h) + ", expected " +
                    std::to_string(width_) + "x" + std::to_string(height_));
    if (out.format != PixelFormat::I420 || out.width != w || out.height != h)
        return fail("decoder output is not an I420 frame of the JPEG's size");

    const int flags = TJFLAG_FASTDCT | TJFLAG_FASTUPSAMPLE;
    const auto check = [&](int rc) -> Status {
        if (rc == 0) return {};
        if (tjGetErrorCode(tj) == TJERR_WARNING) {
            *damaged = true;
            return {};
        }
        return fail(std::string("JPEG decode failed: ") + tjGetErrorStr2(tj));
    };
    const auto s = [&](int i) { return static_cast<int>(out.planes[i].stride); };

    if (subsamp == TJSAMP_420) {
        unsigned char* planes[3] = {out.planes[0].data, out.planes[1].data, out.planes[2].data};
        int strides[3] = {s(0), s(1), s(2)};
        return check(tjDecompressToYUVPlanes(tj, jpeg, static_cast<unsigned long>(size), planes, w,
                                             strides, h, flags));
    }
    if (subsamp != TJSAMP_422 && subsamp != TJSAMP_444 && subsamp != TJSAMP_GRAY)
        return fail("JPEG chroma subsampling " + std::to_string(subsamp) + " is not supported");

    // Decode in the JPEG's own subsampling into scratch, then convert to 4:2:0.
    const int cw = subsamp == TJSAMP_GRAY ? 0 : tjPlaneWidth(1, w, subsamp);
    const int ch = subsamp == TJSAMP_GRAY ? 0 : tjPlaneHeight(1, h, subsamp);
    const size_t need = static_cast<size_t>(w) * h + 2 * static_cast<size_t>(cw) * ch;
    if (scratch_.size() < need) return fail("decoder scratch too small (not configured?)");
    unsigned char* planes[3] = {
        scratch_.data(), scratch_.data() + static_cast<size_t>(w) * h,
        scratch_.data() + static_cast<size_t>(w) * h + static_cast<size_t>(cw) * ch};
    int strides[3] = {w, cw, cw};
    if (Status st = check(tjDecompressToYUVPlanes(tj, jpeg, static_cast<unsigned long>(size),
                                                  planes, w, strides, h, flags));
        !st)
        return st;
    int rc = 0;
    switch (subsamp) {
        case TJSAMP_422:
            rc = libyuv::I422ToI420(planes[0], w, planes[1], cw, planes[2], cw, out.planes[0].data,
                                    s(0), out.planes[1].data, s(1), out.planes[2].data, s(2), w, h);
            break;
        case TJSAMP_444:
            rc = libyuv::I444ToI420(planes[0], w, planes[1], cw, planes[2], cw, out.planes[0].data,
                                    s(0), out.planes[1].data, s(1), out.planes[2].data, s(2), w, h);
            break;
        default:  // grey
            rc = libyuv::I400ToI420(planes[0], w, out.planes[0].data, s(0), out.planes[1].data,
                                    s(1), out.planes[2].data, s(2), w, h);
            break;
    }
    if (rc != 0) return fail("chroma conversion to I420 failed");
    return {};
}

}  // namespace am::hal
