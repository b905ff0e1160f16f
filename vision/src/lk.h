// Sparse pyramidal Lucas-Kanade (Bouguet's formulation, as OpenCV's calcOpticalFlowPyrLK),
// in fixed point.
//
// For each point, coarse to fine over the pyramid levels: the window around the point in the
// previous frame is sampled bilinearly (flow_sample.h conventions), its Scharr gradients are
// taken on the sampled window (equal to sampling the gradient image: interpolation and
// convolution commute), G = sum [gx^2 gxgy; gxgy gy^2] is accumulated in integers; then
// Gauss-Newton iterations sample the next frame at the current estimate, accumulate
// b = sum (J - I) [gx gy] in integers and step by -G^-1 b (the 2x2 solve in double from
// exact 128-bit integer numerators, so x86-64 and aarch64 give bit-identical results).
//
// The window model is a translation (as OpenCV's): under rotation or affine change of the
// window the estimate is biased, measured on an analytic texture at about 0.05 px mean per
// degree of rotation and 0.03 px per 1 % of scale, for OpenCV and for us alike
// (tests/vision/test_lk.cpp). LkParams::affine adds an affine refinement at level 0
// (lk_affine.cpp) that removes it (3 or 8 degrees: max error about 0.02 px), at about 4x the
// time per point.
//
// Accuracy: positions are quantised to 1/256 pixel in the sampling (flow_sample.h), which puts
// a floor of about 0.003 px under the error; agreement with OpenCV on a real face clip is
// 0.002 px median.
//
// The tracker owns all its buffers: after the first call with the largest point count it
// does not allocate. One tracker per thread. The parameters (LkParams and their validate())
// are in vision/lk_params.h.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/result.h"
#include "flow_sample.h"
#include "pyramid.h"
#include "vision/lk_params.h"

namespace am::vision {

enum class LkStatus : uint8_t {
    Ok,
    OutOfImage,      // the point left the image (or its window left it by a window side)
    Untextured,      // G too weak or singular (flat patch or a single straight edge)
    FailedBackward,  // forward-backward check failed
    LargeResidual,   // residual above LkParams::maxResidual
};

const char* toString(LkStatus status);

class LkTracker {
public:
    // Invalid parameters fall back to the defaults; call setParams() to see why they fail.
    explicit LkTracker(const LkParams& params = {});

    // Validates (validate()) and takes new parameters (resizes the window buffers, the only
    // allocation besides the first track() call with a new largest point count).
    Status setParams(const LkParams& params);
    const LkParams& params() const { return params_; }

    // Tracks prevPts from `prev` to `next` (pyramids of two frames of one size).
    // nextPts: output positions; with useInitialGuess it holds on input a prediction of
    // each point's position in `next` (e.g. from head motion), else it is ignored.
    // status: per point. residual (optional, may be empty): mean absolute difference of the
    // window between the frames at the result, in grey levels (as OpenCV's err).
    // All spans have prevPts.size() elements. Fails only on bad arguments.
    Status track(const Pyramid& prev, const Pyramid& next, std::span<const Vec2f> prevPts,
                 std::span<Vec2f> nextPts, std::span<LkStatus> status,
                 std::span<float> residual = {}, bool useInitialGuess = false);

private:
    LkStatus trackPoint(const Pyramid& prev, const Pyramid& next, int topLevel, Vec2f p, Vec2f& q,
                        bool guess, float* residual);

    // trackPoint's steps (lk.cpp): the template window at tt (its top-left with the 1-pixel
    // ring) sampled from one level of the previous frame into ival_ / gx_ / gy_, pixels
    // outside the frame with zero gradient; and the mean absolute residual of the window
    // at (qx, qy) in the next frame's level 0.
    void sampleWindow(GrayView img, const BilinearTap& tt);
    float windowResidual(GrayView base, double qx, double qy);

    // Affine refinement at level 0 around the converged window centre (cx, cy), in
    // lk_affine.cpp; uses the level-0 template in ival_ / gx_ / gy_. False (centre unchanged)
    // if it does not converge to a plausible warp.
    bool refineAffine(GrayView next, double& cx, double& cy);

    LkParams params_;
    int wp_ = 0;  // window width rounded up to 8 (vector lanes); padding columns have zero gradient
    int ts_ = 0;  // sampled template width (window + 2 for the gradient stencil, rounded up to 8)
    int tw_ = 0;  // template row stride (wp_ + 8)
    std::vector<int16_t> tmpl_;   // (h + 2) x tw_: template samples incl. a 1-pixel ring
    std::vector<int16_t> ival_;   // h x wp_: template intensities
    std::vector<int16_t> gx_;     // h x wp_
    std::vector<int16_t> gy_;     // h x wp_
    std::vector<int16_t> jval_;   // h x wp_: scratch for the residual
    std::vector<uint8_t> patch_;  // border patch (window + 3 pixels square, padded)
    std::vector<Vec2f> back_;     // forward-backward scratch
    std::vector<LkStatus> backStatus_;
};

}  // namespace am::vision
