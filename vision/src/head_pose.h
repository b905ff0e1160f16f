// Head pose from one camera: the cylindrical head model tracker (METHOD.md section 3).
//
// The head is a vertical cylinder in the head frame (axis along y through the origin, the
// face looking toward -z) with an elliptic cross-section: half width r across, depthRatio * r
// toward the face (depthRatio 1: the circular cylinder). At initialisation R = I and T
// follows from the face box and the focal length. Each frame, the template (points on the
// cylinder surface with their intensities) is registered to the new image by Gauss-Newton over the
// twist mu = [wx, wy, wz, tx, ty, tz], coarse to fine on the shared pyramid, with robust (Huber
// IRLS) and geometric (surface angle, self-occlusion) weights; the pose is composed with
// the exponential map. The template is then taken again from the new frame at its pose
// (the dynamic template), and, when the pose is near the key frame taken at the start, the
// frame is registered against that key frame too, so that error does not accumulate.
//
// Intensities and gradients are the fixed-point ones of flow_sample.h (I32 = 32 * grey,
// Scharr = 32 * dI/dx); only the 6x6 normal equations are solved in floating point. All
// buffers are allocated by the constructor: track() allocates nothing. The parameters
// (HeadPoseParams and their validate()) are in vision/head_pose_params.h.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "core/pose.h"
#include "core/result.h"
#include "pyramid.h"
#include "vision/head_pose_params.h"
#include "vision/track_result.h"

namespace am::vision {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat26 = Eigen::Matrix<double, 2, 6>;
using Mat66 = Eigen::Matrix<double, 6, 6>;

// Why a frame was not tracked.
enum class LostReason : uint8_t {
    None,
    TooFewPoints,
    FewInliers,
    LargeResidual,
    Implausible,
    NoLikeness
};
const char* toString(LostReason reason);

struct PoseUpdate {
    bool tracked = false;
    LostReason reason = LostReason::None;
    double inlierShare = 0;  // of the template points visible in the image
    double meanResidualGrey = 0;
    double correlation = 0;  // of template and image over the points, -1..1
    int points = 0;          // template points used at level 0
    bool keyframeUsed = false;
};

class HeadPoseTracker {
public:
    // The parameters are taken as they are; init() fails when they do not validate().
    explicit HeadPoseTracker(const HeadPoseParams& params);

    // Starts on this frame at a known pose: `face` is the face's rotation and the camera-frame
    // position (mm) of the point the cylinder's axis passes through, `faceSizeMm` the face's
    // frontal width and height (the 68-landmark box), as landmark_pose.h gives them. The
    // cylinder is scaled so that the face spans 1 / faceWidthShare of its width; it samples
    // the template and the first key frame. The pyramid must have gradients
    // (PyramidParams::gradients).
    Status init(const Pyramid& frame, const Pose& face, const Eigen::Vector2d& faceSizeMm);
    // The same with the face in `box` (level-0 pixels) taken as frontal (R = I), the fallback
    // when no landmark pose is trusted.
    Status init(const Pyramid& frame, const Box& box);

    // Registers the template to the next frame and updates the pose.
    PoseUpdate track(const Pyramid& frame);

    // Re-registration against an independent pose (the landmarks'): the head takes the
    // rotation R about its axis, and the dynamic template is taken again from `frame` (the
    // frame last tracked) at that pose, so that the next frame registers from it.
    void reregister(const Pyramid& frame, const Mat3& R);
    // Cylinder units per face millimetre (init()'s scale): the face's pose in mm is the
    // head's with T divided by this.
    double faceScale() const { return faceScale_; }

    // Whether track() registers against the start's key frame when near it (default on).
    void useKeyframe(bool use) { useKeyframe_ = use; }
    bool initialised() const { return initialised_; }
    // Forgets the face (until the next init()).
    void reset() { initialised_ = false; }
    const Pose& pose() const { return pose_; }
    const HeadPoseParams& params() const { return params_; }

    // The image point (level 0 of a width x height frame) of a head-frame point at the
    // current pose.
    Eigen::Vector2d projectHead(const Vec3& pHead, int width, int height) const;
    // The camera-frame direction (z = 1) of the ray through image point uv.
    Vec3 viewRay(const Eigen::Vector2d& uv, int width, int height) const;

    // The projection of a camera-frame point X at focal f: u = f * (x, y) / z + c, and its
    // Jacobian with respect to mu at mu = 0 (METHOD.md: F_mu). Public for tests.
    static Eigen::Vector2d project(const Vec3& X, double f, double cx, double cy);
    static Mat26 projectionJacobian(const Vec3& X, double f);
    // The derivative with respect to mu (at mu = 0) of the image intensity at the projection
    // of camera-frame point Xc, for the image gradient (gx, gy) there: J = [Xc x q, q] with
    // q = (a, b, -(a x + b y) / z), a = gx f / z, b = gy f / z, the gradient pulled back
    // through the projection (gx F0 + gy F1 of projectionJacobian without forming F). One
    // row of the registration's normal equations per template point.
    static Vec6 intensityJacobian(const Vec3& Xc, double gx, double gy, double f);
    // The point X moved by the twist mu, exactly as the pose update applies it.
    static Vec3 applyTwist(const Vec6& mu, const Vec3& X);
    // Pose after the twist mu in camera coordinates: R' = exp(w) R, T' = exp(w) T + t.
    static Pose compose(const Vec6& mu, const Pose& pose);

private:
    // Template points on the cylinder and their intensities at every pyramid level.
    struct Template {
        std::vector<Eigen::Vector3f> points;            // head frame, mm
        std::vector<Eigen::Vector3f> normals;           // head frame, unit surface normals
        std::array<std::vector<int16_t>, 5> intensity;  // I32 per level
        int count = 0;
        Pose pose;  // pose it was taken at
    };

    void allocate(Template& t) const;
    // Ray-casts a grid over the visible face part of the cylinder at pose_ and samples it.
    void sampleTemplate(const Pyramid& frame, Template& t);
    // Gauss-Newton of template `t` against `frame` on its `levels` finest pyramid levels,
    // coarse to fine, starting at and updating `pose`. Returns the level-0 statistics.
    PoseUpdate registerTemplate(const Pyramid& frame, const Template& t, Pose& pose, int levels);
    // registerTemplate's steps, each over the first n points (every stride-th of `t`).
    struct LevelCamera {
        double f, cx, cy;  // focal length and principal point in the level's pixels
        int stride;        // every stride-th template point is used at this level
    };
    struct ViewLimits {
        double cosMax = 0;  // points seen more obliquely take no part
        float cosCore = 0;  // points seen within this judge the fit
    };
    struct BrightnessMatch {
        double gain = 1, bias = 0;  // image = gain * template + bias
        double correlation = 0;
    };
    struct NormalEquations {
        Mat66 H;
        Vec6 g;
        double absSum = 0;  // sum of |residual| over the core points
        int inliers = 0, core = 0;
    };
    // The points in the camera frame (cam_) and the level's image (uv_).
    void projectPoints(const Template& t, const Pose& pose, const LevelCamera& cam, int n);
    // The points' weights (weight_, the root of the cosine to the ray) and the template's
    // brightness matched to the image over the core points; false when too few are seen.
    bool weighAndMatch(const Template& t, const Pose& pose, const std::vector<int16_t>& templ,
                       int stride, int n, const ViewLimits& view, BrightnessMatch& match);
    // The residuals (residual_) of the m weighted points and their robust sigma.
    double robustResiduals(const std::vector<int16_t>& templ, int stride, int n,
                           const BrightnessMatch& match, int& m);
    // The Huber-weighted Gauss-Newton normal equations and the core points' statistics.
    NormalEquations normalEquations(int n, double huber, float cosCore, double fl) const;
    double principalX(int width) const { return params_.cx >= 0 ? params_.cx : (width - 1) * 0.5; }
    double principalY(int height) const {
        return params_.cy >= 0 ? params_.cy : (height - 1) * 0.5;
    }

    HeadPoseParams params_;
    Pose pose_;
    bool initialised_ = false;
    bool useKeyframe_ = true;
    float yMinMm_ = 0, yMaxMm_ = 0;  // the face's extent along the cylinder axis
    double faceScale_ = 1;

    Template current_;
    Template keyframe_;  // the start's, at the init() pose

    // Per-point scratch for one pass (maxPoints long).
    std::vector<Eigen::Vector2f> uv_;
    std::vector<int16_t> sampled_, gx_, gy_;
    std::vector<uint8_t> valid_;
    std::vector<float> residual_, weight_, sortScratch_;
    std::vector<int> histogram_;  // robustResiduals' median buckets
    std::vector<Eigen::Vector3f> cam_;
};

}  // namespace am::vision
