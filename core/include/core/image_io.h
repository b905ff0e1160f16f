// Still images on disk: PNG and JPEG in (stb_image), PNG out (stb_image_write).
#pragma once

#include <string>

#include "core/image.h"
#include "core/result.h"

namespace am {

// Images wider or taller than this are refused before decoding (as clips are).
constexpr int kMaxImageSide = 8192;

Result<RgbImage> loadRgb(const std::string& path);
Result<GrayImage> loadGray(const std::string& path);  // also PGM, as the ORL faces come
Status savePng(const std::string& path, const RgbImage& image);
Status savePng(const std::string& path, GrayView image);

// Peak signal-to-noise ratio in dB of two images of the same size (infinity when equal).
double psnr(const RgbImage& a, const RgbImage& b);
double psnr(GrayView a, GrayView b);

}  // namespace am
