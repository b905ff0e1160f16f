#include "feature_tracker.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "param_table.h"

namespace am::vision {
namespace {

constexpr double kDeg = M_PI / 180.0;

// How far each feature stands in front of (+) or behind (-) the front of the head model's
// cylinder, in outer-eye distances, on an average face: the MediaPipe canonical face mesh
// (assets/avatar/canonical_face_model.obj, each feature the mean of its iBUG vertices as in
// core/features.h), with the elliptic cylinder of HeadPoseParams (depth ratio 1.6, half width
// = the 68 points' box width / (2 * 1.45)) fitted to the mesh's face vertices by least squares
// (the part the head tracker's template covers: within 60 deg of the front, brows to chin).
// tests/render/test_feature_depth.cpp recomputes these from the mesh.
//
// Why: one camera cannot see depth, and a point put at the wrong depth at initialisation
// moves differently from the real one when the head turns: the difference is read as
// expression (about depth error x sin(yaw)). On the cylinder itself the nose tip would be
// 0.21 eye distances (19 mm) too deep and the outer brows would miss it altogether.
constexpr std::array<double, kFeatureCount> kFeatureDepth = {
    -0.282, -0.216, -0.212, -0.222,  // right eye: outer, inner, top, bottom
    -0.282, -0.216, -0.212, -0.222,  // left eye
    -0.460, -0.041, -0.460, -0.041,  // brows: right outer, right inner, left outer, left inner
    -0.157, -0.157, 0.034,  -0.016,  // mouth right, left, lip top, lip bottom
    0.214,                           // nose tip
};

// Each feature's surface normal on the same mesh (head frame: x right, y down, z away from
// the camera): the outer brows face 61 degrees sideways, the rest within 27 degrees of the
// front. A point seen more obliquely than FeatureTrackerParams::maxViewAngleDeg is not
// trusted: its texture is foreshortened or gone behind the face's curve, and LK follows
// whatever is left.
constexpr std::array<std::array<double, 3>, kFeatureCount> kFeatureNormal = {{
    {-0.38, 0.34, -0.86},
    {-0.45, -0.07, -0.89},
    {-0.12, 0.38, -0.92},
    {-0.18, 0.02, -0.98},
    {0.38, 0.34, -0.86},
    {0.45, -0.07, -0.89},
    {0.12, 0.38, -0.92},
    {0.18, 0.02, -0.98},
    {-0.88, -0.06, -0.48},
    {-0.11, -0.08, -0.99},
    {0.88, -0.06, -0.48},
    {0.11, -0.08, -0.99},
    {-0.19, 0.21, -0.96},
    {0.19, 0.21, -0.96},
    {0.00, 0.13, -0.99},
    {0.00, 0.42, -0.91},
    {0.00, -0.15, -0.99},
}};

// The range of motion of each feature, in outer-eye distances (a generous bound on a face:
// a wide-open jaw moves the lower lip about 0.4, a raised brow 0.1, a closing lid 0.1).
constexpr std::array<double, kFeatureCount> kMaxDv = {
    0.06, 0.06, 0.12, 0.06,  // right eye: corners, top lid, bottom lid
    0.06, 0.06, 0.12, 0.06,  // left eye
    0.15, 0.15, 0.15, 0.15,  // brows
    0.25, 0.25, 0.20, 0.45,  // mouth corners, upper lip, lower lip
    0.06,                    // nose tip
};

// The points each feature is re-found from when it is lost: its own group.
constexpr std::array<std::array<int8_t, 4>, kFeatureCount> kNeighbours = {{
    {1, 2, 3, -1},
    {0, 2, 3, -1},
    {0, 1, 3, -1},
    {0, 1, 2, -1},  // right eye
    {5, 6, 7, -1},
    {4, 6, 7, -1},
    {4, 5, 7, -1},
    {4, 5, 6, -1},  // left eye
    {9, -1, -1, -1},
    {8, -1, -1, -1},
    {11, -1, -1, -1},
    {10, -1, -1, -1},  // brows
    {13, 14, 15, -1},
    {12, 14, 15, -1},
    {12, 13, 15, -1},
    {12, 13, 14, -1},  // mouth
    {-1, -1, -1, -1},  // nose tip
}};

// The stabilisation corrects the head pose by at most this rotation.
constexpr double kMaxCorrectionDeg = 5;

// Brightness changes smaller than this are not matched (see track()).
constexpr double kGainDeadBand = 0.04;

// A lost point's last dv fades to neutral by this factor a frame.
constexpr double kFade = 0.9;
// Confidence of a point re-found from its neighbours: placed, not seen.
constexpr float kRefoundConfidence = 0.25f;
// A tracked point's confidence falls from 1 to kMinTrackedConfidence as its LK residual
// rises to LkParams::maxResidual (this many grey levels when that is off): it was seen.
constexpr float kConfidenceResidualGrey = 40.f;
constexpr float kMinTrackedConfidence = 0.3f;

double smoothingAlpha(double cutoffHz, double dtS) {
    const double tau = 1.0 / (2 * M_PI * cutoffHz);
    return 1.0 / (1.0 + tau / dtS);
}

double angleBetweenDeg(const Mat3& a, const Mat3& b) {
    const double c = std::clamp(((a.transpose() * b).trace() - 1.0) * 0.5, -1.0, 1.0);
    return std::acos(c) / kDeg;
}

// The ranges of OneEuroParams and FeatureTrackerParams (feature_tracker.h).
constexpr ParamRange<OneEuroParams> kOneEuroRanges[] = {
    {"minCutoffHz", &OneEuroParams::minCutoffHz, 0.01, 30},
    {"beta", &OneEuroParams::beta, 0, 10},
    {"dCutoffHz", &OneEuroParams::dCutoffHz, 0.01, 30},
};
using FP = FeatureTrackerParams;
constexpr ParamRange<FP> kFeatureRanges[] = {
    {"windowShare", &FP::windowShare, 0.05, 1},        {"anchorNearDeg", &FP::anchorNearDeg, 0, 45},
    {"anchorAgreePx", &FP::anchorAgreePx, 0.1, 20},    {"maxDvScale", &FP::maxDvScale, 0.2, 5},
    {"maxViewAngleDeg", &FP::maxViewAngleDeg, 30, 90},
};

}  // namespace

Status validate(const OneEuroParams& params) {
    return checkRanges<OneEuroParams>("one euro filter", params, kOneEuroRanges);
}

Status validate(const FeatureTrackerParams& params) {
    if (Status st = checkRanges<FP>("features", params, kFeatureRanges); !st) return st;
    if (Status st = validate(params.lk); !st) return fail("features: " + st.error());
    if (Status st = validate(params.smoothing); !st) return fail("features: " + st.error());
    return {};
}

Vec3 OneEuroFilter3::filter(const Vec3& x, double dtS, const OneEuroParams& p) {
    if (!primed_ || !(dtS > 0)) {
        x_ = x;
        dx_.setZero();
        primed_ = true;
        return x_;
    }
    const Vec3 rawSpeed = (x - x_) / dtS;
    dx_ += smoothingAlpha(p.dCutoffHz, dtS) * (rawSpeed - dx_);
    const double cutoff = p.minCutoffHz + p.beta * dx_.norm();
    x_ += smoothingAlpha(cutoff, dtS) * (x - x_);
    return x_;
}

FeatureTracker::FeatureTracker(const FeatureTrackerParams& params)
    : params_(params), lk_(params.lk) {}

Status FeatureTracker::init(const Pyramid& frame, const HeadPoseTracker& head,
                            const std::array<Eigen::Vector2f, kFeatureCount>& points) {
    initialised_ = false;
    if (Status st = validate(params_); !st) return st;
    if (frame.empty() || !head.initialised()) return fail("features: no head pose to start from");
    const int w = frame.level(0).width(), h = frame.level(0).height();
    const Pose& pose = head.pose();
    const double f = head.params().focalPx;
    const auto& p = points;
    const double eyePx =
        (p[static_cast<int>(Feature::LEyeOuter)] - p[static_cast<int>(Feature::REyeOuter)]).norm();
    if (!(eyePx >= 4)) return fail("features: the eye corners are too close together");
    for (const auto& q : p)
        if (!(q.x() >= 0 && q.y() >= 0 && q.x() <= w - 1 && q.y() <= h - 1))
            return fail("features: a feature point lies outside the picture");

    // The front of the head model (the cylinder's nearest point to the camera, on the face's
    // axis) sets the face's depth; the outer-eye distance at that depth sets its scale.
    const Vec3 frontCam =
        pose.toCamera(Vec3(0, 0, -head.params().radiusMm * head.params().depthRatio));
    const double frontZ = frontCam.z();
    if (!(frontZ > 1)) return fail("features: the head model is behind the camera");
    eyeDistMm_ = eyePx * frontZ / f;
    for (int i = 0; i < kFeatureCount; ++i) {
        const Vec3 ray = head.viewRay(p[static_cast<size_t>(i)].cast<double>(), w, h);
        const double z = frontZ - kFeatureDepth[static_cast<size_t>(i)] * eyeDistMm_;
        v0_[static_cast<size_t>(i)] = pose.toHead(ray * z);
        dv_[static_cast<size_t>(i)].setZero();
        dvSmooth_[static_cast<size_t>(i)].setZero();
        filters_[static_cast<size_t>(i)].reset();
        flags_[static_cast<size_t>(i)] = FeatureStatus::Tracked;
        anchorPts_[static_cast<size_t>(i)] = p[static_cast<size_t>(i)];
        prevPts_[static_cast<size_t>(i)] = p[static_cast<size_t>(i)];
    }

    // The LK window follows the face's size in the picture.
    LkParams lk = params_.lk;
    lk.windowSize =
        std::clamp(static_cast<int>(std::lround(params_.windowShare * eyePx)) | 1, 7, 31);
    lk.maxLevel = std::min(lk.maxLevel, frame.levels() - 1);
    if (Status s = lk_.setParams(lk); !s) return fail("features: " + s.error());
    if (params_.anchorNearDeg > 0 || params_.matchBrightness) {
        PyramidParams pp;
        pp.maxLevel = lk.maxLevel;
        if (Status s = anchor_.build(frame.level(0), pp); !s) return fail("features: " + s.error());
        anchorPose_ = pose;
        if (params_.matchBrightness) {
            // The first frame is its own match; the buffers are made here, not per frame.
            if (Status s = matched_[0].build(frame.level(0), pp); !s)
                return fail("features: " + s.error());
            if (Status s = matched_[1].build(frame.level(0), pp); !s)
                return fail("features: " + s.error());
            matchedCur_ = 0;
            lastMatched_ = false;
            if (scaled_.width() != w || scaled_.height() != h) scaled_ = GrayImage(w, h);
        }
    }
    gain_ = 1;
    initialised_ = true;
    return {};
}

void FeatureTracker::initial(std::array<FeaturePoint, kFeatureCount>& out) const {
    for (int i = 0; i < kFeatureCount; ++i) {
        FeaturePoint& o = out[static_cast<size_t>(i)];
        o.x = anchorPts_[static_cast<size_t>(i)].x();
        o.y = anchorPts_[static_cast<size_t>(i)].y();
        o.dv = Vec3::Zero();
        o.confidence = initialised_ ? 1.f : 0.f;
    }
}

bool FeatureTracker::visible(int i, const Pose& pose) const {
    const auto& n = kFeatureNormal[static_cast<size_t>(i)];
    const Vec3 normal = pose.R * Vec3(n[0], n[1], n[2]);
    const Vec3 toCamera = -pose.toCamera(v0_[static_cast<size_t>(i)]).normalized();
    return normal.dot(toCamera) >= std::cos(params_.maxViewAngleDeg * kDeg);
}

bool FeatureTracker::displacement(int i, const HeadPoseTracker& head, const Eigen::Vector2f& uv,
                                  int width, int height, Vec3& dv) const {
    // The ray (camera frame, through the origin) against the plane through v_0 whose normal
    // is the head's z axis, both placed by the current pose.
    const Pose& pose = head.pose();
    const Vec3 ray = head.viewRay(uv.cast<double>(), width, height);
    const Vec3 n = pose.R.col(2);
    const Vec3 x0 = pose.toCamera(v0_[static_cast<size_t>(i)]);
    const double denom = n.dot(ray);
    if (std::abs(denom) < 1e-6) return false;  // the plane seen edge on
    const double s = n.dot(x0) / denom;
    if (!(s > 0)) return false;
    dv = pose.toHead(s * ray) - v0_[static_cast<size_t>(i)];
    dv.z() = 0;  // on the plane up to rounding
    return true;
}

// The points that an expression hardly moves (the eye corners and the nose tip) move with
// the skull: their dv is what the head pose got wrong, a small rigid motion. Its least-
// squares estimate, dv_i = t + w x v0_i in x and y (five unknowns: t_x, t_y, w), is taken
// out of every point found (the re-found ones take theirs from these). The stable points' depths
// differ (the nose stands 0.5 eye distances in front of the eye corners), which is what separates a
// small turn from a shift.
Eigen::Matrix<double, 2, 5> FeatureTracker::stabilisationRows(const Vec3& v) {
    // (w x v)_x = w_y v_z - w_z v_y,  (w x v)_y = w_z v_x - w_x v_z.
    Eigen::Matrix<double, 2, 5> rows;
    rows << 1, 0, 0, v.z(), -v.y(),  //
        0, 1, -v.z(), 0, v.x();
    return rows;
}

void FeatureTracker::stabilise(const std::array<bool, kFeatureCount>& ok,
                               std::array<Vec3, kFeatureCount>& dv) {
    constexpr std::array<Feature, 5> stable = {Feature::REyeOuter, Feature::REyeInner,
                                               Feature::LEyeOuter, Feature::LEyeInner,
                                               Feature::NoseTip};
    Eigen::Matrix<double, 10, 5> A = Eigen::Matrix<double, 10, 5>::Zero();
    Eigen::Matrix<double, 10, 1> b = Eigen::Matrix<double, 10, 1>::Zero();
    int n = 0;
    for (const Feature f : stable) {
        const size_t k = static_cast<size_t>(f);
        if (!ok[k]) continue;
        A.middleRows<2>(2 * n) = stabilisationRows(v0_[k]);
        b(2 * n) = dv[k].x();
        b(2 * n + 1) = dv[k].y();
        ++n;
    }
    correctionT_.setZero();
    correctionW_.setZero();
    if (n < 4) return;  // too few to tell a turn from a shift
    const Eigen::Matrix<double, 5, 1> x = (A.transpose() * A).ldlt().solve(A.transpose() * b);
    const Vec3 t(x(0), x(1), 0), w(x(2), x(3), x(4));
    // A head pose off by more than a few degrees or a tenth of the eye distance is not what
    // this corrects: then the stable points themselves are wrong (LK misled), and taking
    // their motion out would move every point with them.
    if (!(w.norm() <= kMaxCorrectionDeg * kDeg && t.norm() <= 0.1 * eyeDistMm_)) return;
    correctionT_ = t;
    correctionW_ = w;
    for (int i = 0; i < kFeatureCount; ++i) {
        if (!ok[static_cast<size_t>(i)]) continue;
        Vec3& d = dv[static_cast<size_t>(i)];
        d -= t + w.cross(v0_[static_cast<size_t>(i)]);
        d.z() = 0;
    }
}

// The mean grey of the central face now (the box of the eye corners, mouth corners and lips
// at their predicted places) over the same box in the first frame. A box this big (the face
// between the eyes and below the mouth) is hardly changed by its texture moving, by an eye
// closing or a mouth opening; a wrong gain would bias LK as a light change does.
double FeatureTracker::estimateGain(GrayView next) const {
    constexpr std::array<Feature, 7> corners = {
        Feature::REyeOuter,  Feature::LEyeOuter, Feature::REyeInner, Feature::LEyeInner,
        Feature::MouthRight, Feature::MouthLeft, Feature::LipBottom};
    auto boxMean = [&](GrayView g, const std::array<Eigen::Vector2f, kFeatureCount>& pts) {
        float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
        for (const Feature f : corners) {
            const Eigen::Vector2f& p = pts[static_cast<size_t>(f)];
            x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y());
            x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
        }
        const int ax = std::clamp(static_cast<int>(x0), 0, g.width() - 1),
                  bx = std::clamp(static_cast<int>(x1), 0, g.width() - 1);
        const int ay = std::clamp(static_cast<int>(y0), 0, g.height() - 1),
                  by = std::clamp(static_cast<int>(y1), 0, g.height() - 1);
        long sum = 0, n = 0;
        for (int y = ay; y <= by; y += 2) {  // every other row: plenty of pixels
            const uint8_t* row = g.row(y);
            for (int x = ax; x <= bx; ++x) sum += row[x];
            n += bx - ax + 1;
        }
        return n > 0 ? static_cast<double>(sum) / static_cast<double>(n) : 0.0;
    };
    const double a = boxMean(anchor_.level(0), anchorPts_);
    if (a < 16) return gain_;  // too dark to tell
    return std::clamp(boxMean(next, nextPts_) / a, 0.25, 4.0);
}

void FeatureTracker::predict(const HeadPoseTracker& head, int w, int h) {
    for (int i = 0; i < kFeatureCount; ++i) {
        const Eigen::Vector2d q =
            head.projectHead(v0_[static_cast<size_t>(i)] + dv_[static_cast<size_t>(i)], w, h);
        nextPts_[static_cast<size_t>(i)] = q.cast<float>();
    }
}

void FeatureTracker::matchBrightness(const Pyramid& next, const Pyramid*& from,
                                     const Pyramid*& to) {
    const int w = next.level(0).width(), h = next.level(0).height();
    if (params_.matchBrightness && !anchor_.empty() && next.level(0).width() == scaled_.width() &&
        next.level(0).height() == scaled_.height()) {
        // A gain near 1 is taken as 1: the estimate's own error (texture moving through the
        // box) would bias LK more than a light change that small does.
        const double g = estimateGain(next.level(0));
        gain_ = std::abs(g - 1) < kGainDeadBand ? 1.0 : g;
        const bool wasMatched = lastMatched_;
        lastMatched_ = false;
        if (gain_ != 1.0) {
            std::array<uint8_t, 256> lut;
            for (int v = 0; v < 256; ++v)
                lut[static_cast<size_t>(v)] =
                    static_cast<uint8_t>(std::clamp(std::lround(v / gain_), 0L, 255L));
            const GrayView src = next.level(0);
            for (int y = 0; y < h; ++y) {
                const uint8_t* in = src.row(y);
                uint8_t* o = scaled_.row(y);
                for (int x = 0; x < w; ++x) o[x] = lut[in[x]];
            }
            PyramidParams pp;
            pp.maxLevel = lk_.params().maxLevel;
            Pyramid& m = matched_[1 - matchedCur_];
            if (m.build(scaled_.view(), pp)) {
                to = &m;
                lastMatched_ = true;
            }
        }
        if (wasMatched) from = &matched_[matchedCur_];
        if (lastMatched_) matchedCur_ = 1 - matchedCur_;
    } else {
        lastMatched_ = false;
    }
}

void FeatureTracker::acceptPoints(const HeadPoseTracker& head, bool anchored, int w, int h,
                                  std::array<bool, kFeatureCount>& ok,
                                  std::array<Vec3, kFeatureCount>& dv) {
    for (int i = 0; i < kFeatureCount; ++i) {
        const size_t k = static_cast<size_t>(i);
        Eigen::Vector2f q = nextPts_[k];
        bool found = lkStatus_[k] == LkStatus::Ok;
        flags_[k] = FeatureStatus::Tracked;
        // The first frame's view is taken when it fits at least as well as the last
        // frame's: the face looks as it did then (no expression on that point), so it is
        // the drift-free answer. With an expression it fits worse and is left out.
        if (anchored && anchorStatus_[k] == LkStatus::Ok &&
            (!found || ((anchorNext_[k] - q).norm() < params_.anchorAgreePx &&
                        anchorResidual_[k] <= residual_[k]))) {
            q = anchorNext_[k];
            found = true;
            flags_[k] = FeatureStatus::Anchored;
            residual_[k] = anchorResidual_[k];
        }
        if (found && visible(i, head.pose()) && displacement(i, head, q, w, h, dv[k]) &&
            dv[k].norm() <= kMaxDv[k] * params_.maxDvScale * eyeDistMm_) {
            ok[k] = true;
            nextPts_[k] = q;
        }
    }
}

void FeatureTracker::refindFromNeighbours(const HeadPoseTracker& head, int w, int h,
                                          const std::array<bool, kFeatureCount>& ok,
                                          std::array<Vec3, kFeatureCount>& dv) {
    for (int i = 0; i < kFeatureCount; ++i) {
        const size_t k = static_cast<size_t>(i);
        if (ok[k]) continue;
        Vec3 sum = Vec3::Zero();
        int n = 0;
        for (const int8_t j : kNeighbours[k])
            if (j >= 0 && ok[static_cast<size_t>(j)]) {
                sum += dv[static_cast<size_t>(j)];
                ++n;
            }
        dv[k] = n > 0 ? Vec3(sum / n) : Vec3(kFade * dv_[k]);
        nextPts_[k] = head.projectHead(v0_[k] + dv[k], w, h).cast<float>();
        flags_[k] = FeatureStatus::Refound;
    }
}

void FeatureTracker::smoothAndWrite(const HeadPoseTracker& head, int w, int h, double dtS,
                                    const std::array<Vec3, kFeatureCount>& dv,
                                    std::array<FeaturePoint, kFeatureCount>& out) {
    for (int i = 0; i < kFeatureCount; ++i) {
        const size_t k = static_cast<size_t>(i);
        dv_[k] = dv[k];
        dvSmooth_[k] = params_.smooth ? filters_[k].filter(dv[k], dtS, params_.smoothing) : dv[k];
        const Eigen::Vector2d q = head.projectHead(v0_[k] + dvSmooth_[k], w, h);
        FeaturePoint& o = out[k];
        o.x = static_cast<float>(q.x());
        o.y = static_cast<float>(q.y());
        o.dv = dvSmooth_[k] * (kOuterEyeMm / eyeDistMm_);
        if (flags_[k] == FeatureStatus::Refound) {
            o.confidence = kRefoundConfidence;
        } else {
            const float limit =
                params_.lk.maxResidual > 0 ? params_.lk.maxResidual : kConfidenceResidualGrey;
            o.confidence = std::clamp(1.f - residual_[k] / limit, kMinTrackedConfidence, 1.f);
        }
        prevPts_[k] = nextPts_[k];
    }
}

void FeatureTracker::track(const Pyramid& prev, const Pyramid& next, const HeadPoseTracker& head,
                           double dtS, std::array<FeaturePoint, kFeatureCount>& out) {
    if (!initialised_) {
        for (FeaturePoint& o : out) o = FeaturePoint{};
        return;
    }
    const int w = next.level(0).width(), h = next.level(0).height();
    // 1. Prediction: each point's last displacement, placed by the new pose.
    predict(head, w, h);
    // The frames LK compares: as they are, or brightness matched to the first frame.
    const Pyramid* from = &prev;
    const Pyramid* to = &next;
    matchBrightness(next, from, to);
    // 2. Frame to frame.
    // (LK fails only on bad arguments, such as pyramids of two sizes: then nothing is found.)
    if (!lk_.track(*from, *to, prevPts_, nextPts_, lkStatus_, residual_, /*useInitialGuess=*/true))
        lkStatus_.fill(LkStatus::OutOfImage);

    // 3. From the first frame, while the view is near it: drift-free when it agrees.
    const bool anchored = params_.anchorNearDeg > 0 && !anchor_.empty() &&
                          angleBetweenDeg(anchorPose_.R, head.pose().R) < params_.anchorNearDeg;
    if (anchored) {
        anchorNext_ = nextPts_;
        if (!lk_.track(anchor_, *to, anchorPts_, anchorNext_, anchorStatus_, anchorResidual_, true))
            anchorStatus_.fill(LkStatus::OutOfImage);
    }

    // 4. Displacements of the points found, outliers out.
    std::array<bool, kFeatureCount> ok{};
    std::array<Vec3, kFeatureCount> dv{};
    acceptPoints(head, anchored, w, h, ok, dv);
    // 5. What the head pose got wrong, out of every point found (see stabilise()).
    if (params_.stabilise) stabilise(ok, dv);
    // 6. The others from their neighbours, else fading to neutral (values that already had
    // the pose's error taken out: it is not taken out again).
    refindFromNeighbours(head, w, h, ok, dv);
    // 7. Smoothing and the result.
    smoothAndWrite(head, w, h, dtS, dv, out);
}

}  // namespace am::vision
