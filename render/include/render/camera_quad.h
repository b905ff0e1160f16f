// The camera image as a textured quad, mirrored left-right as a mirror shows it: the
// first picture of the appliance, and later the optional inset beside the avatar.
// Draws into the current GL context; YUV 4:2:0 planes in, BT.601 limited-range
// conversion in the fragment shader (no RGB conversion on the CPU).
#pragma once

#include "core/image.h"
#include "core/result.h"

namespace am::render {

class CameraQuad {
public:
    CameraQuad() = default;
    CameraQuad(const CameraQuad&) = delete;
    CameraQuad& operator=(const CameraQuad&) = delete;
    ~CameraQuad();

    // Compiles the shaders and makes the textures; needs a current GLES 3 context.
    Status initGl();
    // Uploads a frame (u and v at half size). Reallocates the textures only on a size change.
    void upload(GrayView y, GrayView u, GrayView v);
    // Draws the last upload into the viewport rectangle (GL window coordinates).
    void draw(int x, int y, int width, int height, bool mirror = true) const;
    bool hasImage() const { return width_ > 0; }

private:
    unsigned program_ = 0;
    unsigned vao_ = 0;
    unsigned textures_[3] = {0, 0, 0};
    int mirrorLocation_ = -1;
    int width_ = 0;
    int height_ = 0;
};

}  // namespace am::render
