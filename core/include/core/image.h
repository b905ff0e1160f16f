// Images: a non-owning view (pointer, size, stride) and an owning image.
//
// Views are what every vision function takes: a camera buffer, a pyramid level or an
// owning Image all look the same through them. A view never owns or frees memory; the
// caller keeps the pixels alive for as long as the view is used.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace am {

template <class T>
class ImageView {
public:
    using Pixel = T;

    ImageView() = default;
    // stride is in elements of T, not bytes.
    ImageView(T* data, int width, int height, std::ptrdiff_t stride)
        : data_(data), width_(width), height_(height), stride_(stride) {}
    ImageView(T* data, int width, int height) : ImageView(data, width, height, width) {}

    // A view of mutable pixels converts to a view of const ones.
    template <class U, class = std::enable_if_t<std::is_same_v<const U, T>>>
    ImageView(const ImageView<U>& other)  // NOLINT: implicit by design
        : ImageView(other.data(), other.width(), other.height(), other.stride()) {}

    T* data() const { return data_; }
    int width() const { return width_; }
    int height() const { return height_; }
    std::ptrdiff_t stride() const { return stride_; }
    bool empty() const { return data_ == nullptr || width_ <= 0 || height_ <= 0; }

    T* row(int y) const {
        assert(y >= 0 && y < height_);
        return data_ + y * stride_;
    }
    T& operator()(int x, int y) const {
        assert(x >= 0 && x < width_);
        return row(y)[x];
    }
    bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

    // The sub-rectangle [x, x + w) x [y, y + h); the caller keeps it inside the view.
    ImageView sub(int x, int y, int w, int h) const {
        assert(x >= 0 && y >= 0 && x + w <= width_ && y + h <= height_);
        return ImageView(data_ + y * stride_ + x, w, h, stride_);
    }

private:
    T* data_ = nullptr;
    int width_ = 0;
    int height_ = 0;
    std::ptrdiff_t stride_ = 0;
};

// An image that owns its pixels. Rows are padded to a multiple of 16 elements so that
// vector loops may run over whole rows; resize() keeps the allocation when it is large
// enough, so a reused Image does not allocate per frame.
template <class T>
class Image {
public:
    Image() = default;
    Image(int width, int height) { resize(width, height); }

    void resize(int width, int height) {
        width_ = width;
        height_ = height;
        stride_ = (static_cast<std::ptrdiff_t>(width) + 15) & ~std::ptrdiff_t{15};
        const size_t need = static_cast<size_t>(stride_) * static_cast<size_t>(height);
        if (pixels_.size() < need) pixels_.resize(need);
    }
    void fill(T value) { std::fill(pixels_.begin(), pixels_.end(), value); }

    int width() const { return width_; }
    int height() const { return height_; }
    std::ptrdiff_t stride() const { return stride_; }
    bool empty() const { return width_ <= 0 || height_ <= 0; }
    T* data() { return pixels_.data(); }
    const T* data() const { return pixels_.data(); }
    T* row(int y) { return data() + y * stride_; }
    const T* row(int y) const { return data() + y * stride_; }
    T& operator()(int x, int y) { return row(y)[x]; }
    const T& operator()(int x, int y) const { return row(y)[x]; }

    ImageView<T> view() { return {data(), width_, height_, stride_}; }
    ImageView<const T> view() const { return {data(), width_, height_, stride_}; }
    operator ImageView<T>() { return view(); }              // NOLINT: implicit by design
    operator ImageView<const T>() const { return view(); }  // NOLINT: implicit by design

private:
    std::vector<T> pixels_;
    int width_ = 0;
    int height_ = 0;
    std::ptrdiff_t stride_ = 0;
};

using GrayView = ImageView<const uint8_t>;
using GrayImage = Image<uint8_t>;

// Interleaved 8-bit RGB, 3 bytes a pixel (stride in bytes).
struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> pixels;  // width * height * 3
    uint8_t* row(int y) { return pixels.data() + static_cast<size_t>(y) * width * 3; }
    const uint8_t* row(int y) const { return pixels.data() + static_cast<size_t>(y) * width * 3; }
};

}  // namespace am
