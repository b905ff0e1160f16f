// Facial feature points after initialisation (METHOD.md section 4): tracked each frame with
// the shared LK, predicted by the head's motion, and turned into expression displacements
// dv in the head frame with the head motion removed.
//
// Init. The 17 points found at detection (landmarks.h) are back-projected at the initial
// pose: each ray is cut at the depth an average face puts that feature at, relative to the
// front of the head model's cylinder (kFeatureDepth in feature_tracker.cpp: the nose tip
// stands out of the face, the eye corners and outer brows sit behind its front). These
// are v_0, the neutral face in the head frame.
//
// Each frame, with the head pose already registered on the frame:
//  1. prediction: v_0 + dv of the last frame, placed by the new pose and projected;
//  2. LK from the last frame, from the last positions, starting at the prediction, with a
//     forward-backward check, on frames brightness-matched to the first one (the central
//     face's mean grey; LK compares grey levels, so a light change would read as motion);
//  3. near the pose it started at, each point is also tracked from the first frame (the
//     anchor), so that frame-to-frame drift does not accumulate while the face is near its
//     neutral view; the anchored result is taken when it agrees with the tracked one;
//  4. back-projection: the ray through the tracked point meets the feature's plane (through
//     v_0, facing the head's z axis) at the current pose: v_f = R^-1 (v_p - T), dv = v_f - v_0.
//     The plane is a choice: one camera sees no depth, so dv has no head-z part and the
//     unobservable direction cannot drift;
//  5. outliers (|dv| beyond the feature's range of motion, points facing away) and LK
//     failures are left out; the eye corners and the nose tip, which an expression hardly
//     moves, give the small rigid motion the head pose missed, taken out of the others;
//  6. the points left out are re-found from the face geometry: the mean dv of the point's
//     neighbours (its eye, its brow, the mouth) where they were tracked, else its own last
//     dv fading to neutral; their confidence is low and LK starts from there next frame;
//  7. smoothing: a One Euro filter per point on dv (Casiez et al. 2012): a low cutoff when
//     the point is still (jitter removed), rising with its speed (no lag when a mouth
//     opens or an eye closes).
//
// Units: the head tracker's millimetres follow from the head size it assumes, so dv is given
// in the millimetres of a face whose outer eye corners are kOuterEyeMm apart (an adult's
// typical 90 mm): the avatar's retargeting scales from there.
//
// All buffers are the object's: track() allocates nothing. The parameters
// (FeatureTrackerParams, OneEuroParams and their validate()) are in
// vision/feature_tracker_params.h.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/features.h"
#include "core/result.h"
#include "head_pose.h"
#include "lk.h"
#include "pyramid.h"
#include "vision/feature_tracker_params.h"
#include "vision/track_result.h"

namespace am::vision {

inline constexpr double kOuterEyeMm = 90;

// A One Euro filter on a 3-vector: one cutoff for the three components, from the
// vector's speed.
class OneEuroFilter3 {
public:
    void reset() { primed_ = false; }
    Vec3 filter(const Vec3& x, double dtS, const OneEuroParams& p);

private:
    Vec3 x_ = Vec3::Zero();
    Vec3 dx_ = Vec3::Zero();
    bool primed_ = false;
};

// Per-point flags of the last frame (for tests and the stats).
enum class FeatureStatus : uint8_t { Tracked, Anchored, Refound };

class FeatureTracker {
public:
    explicit FeatureTracker(const FeatureTrackerParams& params = {});

    // Starts on the frame the head tracker was initialised on: `points` are the 17 feature
    // points in that frame (core/features.h order). Fails when a point's ray misses the
    // head model or the points are degenerate (eyes on top of each other), and when the
    // parameters do not validate().
    Status init(const Pyramid& frame, const HeadPoseTracker& head,
                const std::array<Eigen::Vector2f, kFeatureCount>& points);

    // Tracks the points from `prev` (the last frame given) to `next`, the head pose being
    // already registered on `next`. dtS: time since the last frame. Writes x, y, dv and
    // confidence of every point.
    void track(const Pyramid& prev, const Pyramid& next, const HeadPoseTracker& head, double dtS,
               std::array<FeaturePoint, kFeatureCount>& out);

    // The initial points as a result (dv 0), for the frame init() was called on.
    void initial(std::array<FeaturePoint, kFeatureCount>& out) const;

    bool initialised() const { return initialised_; }
    void reset() { initialised_ = false; }
    const FeatureTrackerParams& params() const { return params_; }
    // The neutral points v_0 (head frame, mm) and the head's outer-eye distance (mm).
    const std::array<Vec3, kFeatureCount>& neutral() const { return v0_; }
    double eyeDistanceMm() const { return eyeDistMm_; }
    const std::array<FeatureStatus, kFeatureCount>& status() const { return flags_; }
    double gain() const { return gain_; }  // the last frame's brightness over the first's
    // The last frame's stabilisation: the small rigid motion (head frame: rotation vector w,
    // translation t, tracker mm) that the stable points showed on top of the head pose.
    const Vec3& correctionW() const { return correctionW_; }
    const Vec3& correctionT() const { return correctionT_; }
    // The stabilisation's model of a stable point v0 (head frame) moved by the small rigid
    // motion x = (t_x, t_y, w_x, w_y, w_z): its image-plane dv, the x and y of t + w x v0,
    // is rows(v0) * x. Its Jacobian, two rows of the least squares per point.
    static Eigen::Matrix<double, 2, 5> stabilisationRows(const Vec3& v0);

private:
    // Whether point i faces the camera within maxViewAngleDeg at this pose.
    bool visible(int i, const Pose& pose) const;
    void stabilise(const std::array<bool, kFeatureCount>& ok, std::array<Vec3, kFeatureCount>& dv);
    // dv of image point uv at the current pose: the ray against point i's plane.
    bool displacement(int i, const HeadPoseTracker& head, const Eigen::Vector2f& uv, int width,
                      int height, Vec3& dv) const;
    // track()'s steps (feature_tracker.cpp), for a w x h frame.
    // Each point's last displacement placed by the new pose, in nextPts_.
    void predict(const HeadPoseTracker& head, int w, int h);
    // The frames LK compares (from, to; the given ones on entry): the brightness-matched
    // pyramids instead when the frame's gain to the first frame is not taken as 1.
    void matchBrightness(const Pyramid& next, const Pyramid*& from, const Pyramid*& to);
    // The points found (from the last frame or, when it agrees, the first), their dv and
    // whether each is believed (visible, and within its range of motion).
    void acceptPoints(const HeadPoseTracker& head, bool anchored, int w, int h,
                      std::array<bool, kFeatureCount>& ok, std::array<Vec3, kFeatureCount>& dv);
    // The points not believed: dv from their believed neighbours, else fading to neutral.
    void refindFromNeighbours(const HeadPoseTracker& head, int w, int h,
                              const std::array<bool, kFeatureCount>& ok,
                              std::array<Vec3, kFeatureCount>& dv);
    // dv smoothed, and the result with its confidences.
    void smoothAndWrite(const HeadPoseTracker& head, int w, int h, double dtS,
                        const std::array<Vec3, kFeatureCount>& dv,
                        std::array<FeaturePoint, kFeatureCount>& out);

    FeatureTrackerParams params_;
    LkTracker lk_;
    // The frame's brightness gain relative to the first frame (median over the points).
    double estimateGain(GrayView next) const;

    Pyramid anchor_;  // the first frame
    // The last and this frame brightness matched to the first, built only for frames whose
    // gain is not taken as 1 (with gain 1 the caller's pyramid is the same image).
    Pyramid matched_[2];
    int matchedCur_ = 0;
    bool lastMatched_ = false;  // the last frame was compared in matched_[matchedCur_]
    GrayImage scaled_;
    double gain_ = 1;
    Pose anchorPose_;
    bool initialised_ = false;
    double eyeDistMm_ = 0;
    std::array<Vec3, kFeatureCount> v0_{};
    Vec3 correctionW_ = Vec3::Zero(), correctionT_ = Vec3::Zero();
    std::array<Vec3, kFeatureCount> dv_{};  // last dv, unsmoothed
    std::array<Vec3, kFeatureCount> dvSmooth_{};
    std::array<OneEuroFilter3, kFeatureCount> filters_{};
    std::array<FeatureStatus, kFeatureCount> flags_{};
    std::array<Eigen::Vector2f, kFeatureCount> anchorPts_{};  // positions in the first frame
    std::array<Eigen::Vector2f, kFeatureCount> prevPts_{};
    std::array<Eigen::Vector2f, kFeatureCount> nextPts_{};
    std::array<Eigen::Vector2f, kFeatureCount> anchorNext_{};
    std::array<LkStatus, kFeatureCount> lkStatus_{};
    std::array<LkStatus, kFeatureCount> anchorStatus_{};
    std::array<float, kFeatureCount> residual_{};
    std::array<float, kFeatureCount> anchorResidual_{};
};

}  // namespace am::vision
