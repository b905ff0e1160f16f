#include "core/image_io.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "core/handles.h"
#include "core/input_file.h"

namespace am {
namespace {

struct StbFree {
    void operator()(unsigned char* p) const { stbi_image_free(p); }
};

Result<std::unique_ptr<unsigned char, StbFree>> load(const std::string& path, int channels, int* w,
                                                     int* h) {
    if (auto s = checkRegularFile(path); !s) return Error{s.error()};
    UniqueFile file(path.c_str(), "rb");
    if (!file.isValid()) return fail(path + ": cannot open: " + errnoText(errno));
    int n = 0;
    // The size from the header first: a huge image is refused before it is decoded.
    if (stbi_info_from_file(file.get(), w, h, &n) && (*w > kMaxImageSide || *h > kMaxImageSide))
        return fail(path + ": " + std::to_string(*w) + "x" + std::to_string(*h) +
                    " is larger than " + std::to_string(kMaxImageSide) + " on a side");
    unsigned char* pixels = stbi_load_from_file(file.get(), w, h, &n, channels);
    if (!pixels) return fail(path + ": cannot decode image: " + stbi_failure_reason());
    return std::unique_ptr<unsigned char, StbFree>(pixels);
}

// ORL faces are binary PGM (P5), which stb_image reads too; nothing else needed here.

template <class Sample>
double psnrOf(const Sample& diffSquaredSum, size_t count) {
    if (count == 0) return 0;
    const double mse = static_cast<double>(diffSquaredSum) / static_cast<double>(count);
    if (mse == 0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace

Result<RgbImage> loadRgb(const std::string& path) {
    int w = 0, h = 0;
    auto pixels = load(path, 3, &w, &h);
    if (!pixels) return Error{pixels.error()};
    RgbImage image;
    image.width = w;
    image.height = h;
    image.pixels.assign(pixels->get(), pixels->get() + static_cast<size_t>(w) * h * 3);
    return image;
}

Result<GrayImage> loadGray(const std::string& path) {
    int w = 0, h = 0;
    auto pixels = load(path, 1, &w, &h);
    if (!pixels) return Error{pixels.error()};
    GrayImage image(w, h);
    for (int y = 0; y < h; ++y) std::memcpy(image.row(y), pixels->get() + y * w, w);
    return image;
}

namespace {

// stb's own file writer ignores write errors (a full disk would leave a truncated PNG and
// report success): the PNG is encoded in memory and written here, every step checked.
Status writePng(const std::string& path, int width, int height, int channels, const void* pixels,
                int stride) {
    std::string png;
    auto append = [](void* context, void* data, int size) {
        static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                                   static_cast<size_t>(size));
    };
    if (!stbi_write_png_to_func(append, &png, width, height, channels, pixels, stride))
        return fail(path + ": cannot encode PNG");
    FILE* file = std::fopen(path.c_str(), "wb");
    if (!file) return fail(path + ": cannot write PNG: " + errnoText(errno));
    const bool written = std::fwrite(png.data(), 1, png.size(), file) == png.size();
    const int writeErrno = errno;
    if (std::fclose(file) != 0 || !written)
        return fail(path + ": cannot write PNG: " + errnoText(written ? errno : writeErrno));
    return {};
}

}  // namespace

Status savePng(const std::string& path, const RgbImage& image) {
    return writePng(path, image.width, image.height, 3, image.pixels.data(), image.width * 3);
}

Status savePng(const std::string& path, GrayView image) {
    return writePng(path, image.width(), image.height(), 1, image.data(),
                    static_cast<int>(image.stride()));
}

double psnr(const RgbImage& a, const RgbImage& b) {
    if (a.width != b.width || a.height != b.height) return 0;
    uint64_t sum = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
        const int d = a.pixels[i] - b.pixels[i];
        sum += static_cast<uint64_t>(d * d);
    }
    return psnrOf(sum, a.pixels.size());
}

double psnr(GrayView a, GrayView b) {
    if (a.width() != b.width() || a.height() != b.height()) return 0;
    uint64_t sum = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            const int d = a(x, y) - b(x, y);
            sum += static_cast<uint64_t>(d * d);
        }
    return psnrOf(sum, static_cast<size_t>(a.width()) * a.height());
}

}  // namespace am
