#include "head_pose.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "flow_sample.h"
#include "landmark_pose.h"

namespace am::vision {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kI32 = 1 << kIntensityBits;  // fixed-point intensity scale (32)
// A residual below this many grey levels (after brightness matching) is an inlier.
constexpr double kInlierGrey = 12;
// registerTemplate's steps (why each number, in one line):
// a point nearer the camera than this (mm) is behind it or in the lens: not projected;
constexpr float kMinDepthMm = 1;
// where such a point is put: off any image, so the sampler marks it invalid;
constexpr float kOffImagePx = -1e6f;
// a brightness and contrast match needs a few points to mean anything;
constexpr int kMinMatchPoints = 6;
// a template with less variance than this (I32 units squared) is flat: no contrast to match;
constexpr double kMinVariance = 1;
// the contrast gain a lighting change can plausibly make, at most 2x either way;
constexpr double kMinGain = 0.5, kMaxGain = 2.0;
// the median absolute residual times this is the Gaussian sigma;
constexpr double kMadToSigma = 1.4826;
// the robust sigma is at least this many grey levels (image noise), so a perfect fit does not
// make every point an outlier;
constexpr double kMinSigmaGrey = 2.0;
// the mean residual reported when no point could be judged: far above any LOST threshold.
constexpr double kNoFitGrey = 1e9;
// the median's histogram: buckets of 4 I32 units (1/8 grey level, so that the bucket holding
// the median holds few values) up to 256 grey levels, the last one open; four copies of it;
constexpr int kMedianBucket = 4;
constexpr size_t kMedianBuckets = 2048;
constexpr size_t kMedianLanes = 4;

inline size_t medianBucket(float absResidual) {
    return absResidual < static_cast<float>(kMedianBucket * kMedianBuckets)
               ? static_cast<size_t>(absResidual) / kMedianBucket
               : kMedianBuckets - 1;
}

double rotationAngleDeg(const Mat3& a, const Mat3& b) {
    const double c = std::clamp(((a.transpose() * b).trace() - 1.0) * 0.5, -1.0, 1.0);
    return std::acos(c) / kDeg;
}

// The ray origin + s * d (head frame) against the elliptic cylinder
// (x / r)^2 + (z / (k r))^2 = 1, a circle of radius r once z is divided by k: the nearer
// crossing's s, or -1 when the ray misses it or the crossing is behind the origin.
double rayCylinder(const Vec3& origin, const Vec3& d, double r, double k) {
    const double dz = d.z() / k, oz = origin.z() / k;
    const double a = d.x() * d.x() + dz * dz;
    const double b = 2 * (origin.x() * d.x() + oz * dz);
    const double c = origin.x() * origin.x() + oz * oz - r * r;
    const double disc = b * b - 4 * a * c;
    if (a <= 0 || disc < 0) return -1;
    const double s = (-b - std::sqrt(disc)) / (2 * a);
    return s > 0 ? s : -1;
}

}  // namespace

const char* toString(LostReason reason) {
    switch (reason) {
        case LostReason::None:
            return "none";
        case LostReason::TooFewPoints:
            return "too few face points in view";
        case LostReason::FewInliers:
            return "too few inlier pixels";
        case LostReason::LargeResidual:
            return "large residual";
        case LostReason::Implausible:
            return "implausible pose";
        case LostReason::NoLikeness:
            return "the face no longer looks like the template";
    }
    return "?";
}

HeadPoseTracker::HeadPoseTracker(const HeadPoseParams& params) : params_(params) {
    const size_t n = static_cast<size_t>(std::max(params_.maxPoints, 1));
    allocate(current_);
    allocate(keyframe_);
    uv_.resize(n);
    sampled_.resize(n);
    gx_.resize(n);
    gy_.resize(n);
    valid_.resize(n);
    residual_.resize(n);
    weight_.resize(n);
    sortScratch_.resize(n);
    histogram_.resize(kMedianLanes * kMedianBuckets);
    cam_.resize(n);
}

void HeadPoseTracker::allocate(Template& t) const {
    const size_t n = static_cast<size_t>(std::max(params_.maxPoints, 1));
    t.points.resize(n);
    t.normals.resize(n);
    for (auto& level : t.intensity) level.resize(n);
    t.count = 0;
}

Eigen::Vector2d HeadPoseTracker::project(const Vec3& X, double f, double cx, double cy) {
    return {f * X.x() / X.z() + cx, f * X.y() / X.z() + cy};
}

Eigen::Vector2d HeadPoseTracker::projectHead(const Vec3& pHead, int width, int height) const {
    return project(pose_.toCamera(pHead), params_.focalPx, principalX(width), principalY(height));
}

Vec3 HeadPoseTracker::viewRay(const Eigen::Vector2d& uv, int width, int height) const {
    const double f = params_.focalPx;
    return Vec3((uv.x() - principalX(width)) / f, (uv.y() - principalY(height)) / f, 1.0);
}

Mat26 HeadPoseTracker::projectionJacobian(const Vec3& X, double f) {
    const double x = X.x(), y = X.y(), z = X.z();
    const double s = f / (z * z);
    Mat26 J;
    J << -x * y, x * x + z * z, -y * z, z, 0, -x,  //
        -(y * y + z * z), x * y, x * z, 0, z, -y;
    return s * J;
}

Vec6 HeadPoseTracker::intensityJacobian(const Vec3& Xc, double gx, double gy, double f) {
    const double x = Xc.x(), y = Xc.y(), z = Xc.z(), iz = 1.0 / z;
    const double a = gx * f * iz, b = gy * f * iz, c = -(a * x + b * y) * iz;
    Vec6 J;
    J << y * c - z * b, z * a - x * c, x * b - y * a, a, b, c;
    return J;
}

Vec3 HeadPoseTracker::applyTwist(const Vec6& mu, const Vec3& X) {
    return expSO3(mu.head<3>()) * X + mu.tail<3>();
}

Pose HeadPoseTracker::compose(const Vec6& mu, const Pose& pose) {
    const Mat3 dR = expSO3(mu.head<3>());
    return {orthonormalize(dR * pose.R), dR * pose.T + mu.tail<3>()};
}

Status HeadPoseTracker::init(const Pyramid& frame, const Box& box) {
    if (frame.empty()) return fail("head pose: empty frame");
    if (box.w < 8 || box.h < 8) return fail("head pose: face box too small");
    const GrayView image = frame.level(0);
    // A face cut by the picture's edge is not a frontal template: the part out of view
    // comes in as the head moves, and the cut-off template read that as yaw.
    if (box.x < 0 || box.y < 0 || box.x + box.w > image.width() || box.y + box.h > image.height())
        return fail("head pose: face box not inside the picture");
    // The mean face's width, so that faceScale() means the same after either init.
    const double widthMm = kMeanFaceSizeMm.x(), mmPerPx = widthMm / box.w, f = params_.focalPx;
    const double u = box.x + box.w * 0.5, v = box.y + box.h * 0.5;
    const Pose face{Mat3::Identity(),
                    Vec3((u - principalX(image.width())) * mmPerPx,
                         (v - principalY(image.height())) * mmPerPx, f * mmPerPx)};
    return init(frame, face, Eigen::Vector2d(widthMm, box.h * mmPerPx));
}

Status HeadPoseTracker::init(const Pyramid& frame, const Pose& face,
                             const Eigen::Vector2d& faceSizeMm) {
    if (Status st = validate(params_); !st) return st;
    if (frame.empty() || !frame.hasGradients())
        return fail("head pose: the pyramid needs gradients (PyramidParams::gradients)");
    if (!(faceSizeMm.minCoeff() > 0) || !face.T.allFinite() || face.T.z() <= 0)
        return fail("head pose: no face in front of the camera");
    const double r = params_.radiusMm, k = params_.depthRatio;
    // The cylinder's units: the face's width is faceWidthShare times narrower than the
    // cylinder's 2 r. A scaled scene projects the same, so the pose's rotation is the face's.
    const double scale = params_.faceWidthShare * 2.0 * r / faceSizeMm.x();
    pose_.R = orthonormalize(face.R);
    pose_.T = scale * face.T;
    faceScale_ = scale;
    // The face's extent along the axis, seen at the front of the cylinder.
    const double axisZ = pose_.T.z(), frontZ = (pose_.T + pose_.R * Vec3(0, 0, -k * r)).z();
    if (frontZ <= 1) return fail("head pose: the face is behind the camera");
    yMinMm_ = static_cast<float>(-0.5 * faceSizeMm.y() * scale * frontZ / axisZ);
    yMaxMm_ = -yMinMm_;

    current_.pose = pose_;
    sampleTemplate(frame, current_);
    if (current_.count < 50) return fail("head pose: too few template points on the face");
    keyframe_.pose = pose_;
    sampleTemplate(frame, keyframe_);
    initialised_ = true;
    useKeyframe_ = true;
    return {};
}

void HeadPoseTracker::sampleTemplate(const Pyramid& frame, Template& t) {
    const GrayView image = frame.level(0);
    const double f = params_.focalPx, r = params_.radiusMm, k = params_.depthRatio;
    const double cx = principalX(image.width()), cy = principalY(image.height());
    const Pose& pose = t.pose;
    const Mat3 Rt = pose.R.transpose();
    const Vec3 origin = -(Rt * pose.T);  // the camera centre in the head frame

    // The image box of the face part of the cylinder at this pose.
    double u0 = image.width(), v0 = image.height(), u1 = 0, v1 = 0;
    for (double a = -params_.faceHalfAngleDeg; a <= params_.faceHalfAngleDeg;
         a += params_.faceHalfAngleDeg / 2)
        for (const double y : {static_cast<double>(yMinMm_), static_cast<double>(yMaxMm_)}) {
            const Vec3 Xc =
                pose.toCamera(Vec3(r * std::sin(a * kDeg), y, -k * r * std::cos(a * kDeg)));
            if (Xc.z() <= 1) continue;
            const Eigen::Vector2d p = project(Xc, f, cx, cy);
            u0 = std::min(u0, p.x());
            v0 = std::min(v0, p.y());
            u1 = std::max(u1, p.x());
            v1 = std::max(v1, p.y());
        }
    u0 = std::max(u0, 1.0);
    v0 = std::max(v0, 1.0);
    u1 = std::min(u1, image.width() - 2.0);
    v1 = std::min(v1, image.height() - 2.0);
    t.count = 0;
    if (u1 <= u0 || v1 <= v0) return;
    const double area = (u1 - u0) * (v1 - v0);
    const double step =
        std::max<double>(params_.gridStep, std::sqrt(area / params_.maxPoints) * 1.05);
    const double cosMax = std::cos(params_.maxNormalAngleDeg * kDeg);
    const double cosFace = std::cos(params_.faceHalfAngleDeg * kDeg);

    for (double v = v0; v <= v1; v += step)
        for (double u = u0; u <= u1; u += step) {
            if (t.count >= params_.maxPoints) break;
            const Vec3 d = Rt * Vec3((u - cx) / f, (v - cy) / f, 1.0);
            const double s = rayCylinder(origin, d, r, k);
            if (s <= 0) continue;
            const Vec3 X = origin + s * d;
            if (X.y() < yMinMm_ || X.y() > yMaxMm_) continue;
            if (-X.z() / (k * r) < cosFace) continue;  // beyond the face, toward the ears
            const Vec3 modelNormal = Vec3(X.x(), 0, X.z() / (k * k)).normalized();
            const Vec3 Xc = pose.toCamera(X);
            if ((pose.R * modelNormal).dot(-Xc.normalized()) < cosMax) continue;
            t.normals[static_cast<size_t>(t.count)] = modelNormal.cast<float>();
            t.points[static_cast<size_t>(t.count++)] = X.cast<float>();
        }

    // The template's intensities at every level, at the points' projections.
    const int levels = std::min(params_.levels, frame.levels());
    std::vector<Eigen::Vector2f>& uv = uv_;
    for (int level = 0; level < levels; ++level) {
        const double scale = 1.0 / (1 << level);
        const double fl = f * scale, cxl = (cx + 0.5) * scale - 0.5, cyl = (cy + 0.5) * scale - 0.5;
        for (int i = 0; i < t.count; ++i) {
            const Vec3 Xc = pose.toCamera(t.points[static_cast<size_t>(i)].cast<double>());
            uv[static_cast<size_t>(i)] = project(Xc, fl, cxl, cyl).cast<float>();
        }
        std::vector<uint8_t>& valid = valid_;
        sampleIntensity(frame.level(level),
                        std::span<const Vec2f>(uv.data(), static_cast<size_t>(t.count)),
                        std::span<int16_t>(t.intensity[static_cast<size_t>(level)].data(),
                                           static_cast<size_t>(t.count)),
                        std::span<uint8_t>(valid.data(), static_cast<size_t>(t.count)));
    }
}

void HeadPoseTracker::projectPoints(const Template& t, const Pose& pose, const LevelCamera& cam,
                                    int n) {
    // Per point in float (mm and pixels: 24 bits are plenty); the sums below in double.
    const Eigen::Matrix3f Rf = pose.R.cast<float>();
    const Eigen::Vector3f Tf = pose.T.cast<float>();
    const float flf = static_cast<float>(cam.f), cxf = static_cast<float>(cam.cx),
                cyf = static_cast<float>(cam.cy);
    for (int k = 0; k < n; ++k) {
        const Eigen::Vector3f Xc = Rf * t.points[static_cast<size_t>(k * cam.stride)] + Tf;
        cam_[static_cast<size_t>(k)] = Xc;
        const float iz = Xc.z() > kMinDepthMm ? 1.0f / Xc.z() : 0.0f;
        uv_[static_cast<size_t>(k)] =
            iz > 0 ? Eigen::Vector2f(flf * Xc.x() * iz + cxf, flf * Xc.y() * iz + cyf)
                   : Eigen::Vector2f(kOffImagePx, kOffImagePx);
    }
}

bool HeadPoseTracker::weighAndMatch(const Template& t, const Pose& pose,
                                    const std::vector<int16_t>& templ, int stride, int n,
                                    const ViewLimits& view, BrightnessMatch& match) {
    const Eigen::Matrix3f Rf = pose.R.cast<float>();
    int m = 0;
    double sT = 0, sI = 0, sTT = 0, sTI = 0, sII = 0;
    for (int k = 0; k < n; ++k) {
        const size_t i = static_cast<size_t>(k);
        weight_[i] = 0;
        if (!valid_[i]) continue;
        // The surface normal against the ray.
        const Eigen::Vector3f normal = Rf * t.normals[static_cast<size_t>(k * stride)];
        const Eigen::Vector3f& Xc = cam_[i];
        const double c = -normal.dot(Xc) / Xc.norm();
        if (c < view.cosMax) continue;
        weight_[i] = static_cast<float>(std::sqrt(c));
        if (c < view.cosCore) continue;
        const double T = templ[static_cast<size_t>(k * stride)], I = sampled_[i];
        sT += T;
        sI += I;
        sTT += T * T;
        sTI += T * I;
        sII += I * I;
        ++m;
    }
    if (m < kMinMatchPoints) return false;
    const double meanT = sT / m, meanI = sI / m;
    const double varT = sTT / m - meanT * meanT, cov = sTI / m - meanT * meanI;
    match.gain = varT > kMinVariance ? std::clamp(cov / varT, kMinGain, kMaxGain) : 1.0;
    match.bias = meanI - match.gain * meanT;
    const double varI = sII / m - meanI * meanI;
    match.correlation =
        varT > kMinVariance && varI > kMinVariance ? cov / std::sqrt(varT * varI) : 0;
    return true;
}

double HeadPoseTracker::robustResiduals(const std::vector<int16_t>& templ, int stride, int n,
                                        const BrightnessMatch& match, int& m) {
    // The median |residual| is selected exactly, but not over all m points: a histogram of
    // the values (kMedianBucket I32 units wide, the last bucket open-ended) finds the bucket
    // that holds it, and the selection runs over that bucket's values alone. The histogram
    // is kept in kMedianLanes interleaved copies, so that residuals of one size, which come
    // in runs, do not wait on each other's counts.
    std::fill(histogram_.begin(), histogram_.end(), 0);
    m = 0;
    for (int k = 0; k < n; ++k) {
        const size_t i = static_cast<size_t>(k);
        if (weight_[i] <= 0) continue;
        residual_[i] = static_cast<float>(
            sampled_[i] - (match.gain * templ[static_cast<size_t>(k * stride)] + match.bias));
        const float a = std::abs(residual_[i]);
        const size_t lane = static_cast<size_t>(m % kMedianLanes) * kMedianBuckets;
        sortScratch_[static_cast<size_t>(m++)] = a;
        ++histogram_[lane + medianBucket(a)];
    }
    if (m == 0) return kMinSigmaGrey * kI32;
    const int k = m / 2;  // the median's rank, as nth_element(begin + m / 2) takes it
    const auto count = [this](size_t b) {
        int c = 0;
        for (size_t lane = 0; lane < kMedianLanes; ++lane)
            c += histogram_[lane * kMedianBuckets + b];
        return c;
    };
    size_t bucket = 0;
    int below = 0;
    for (int c = count(0); below + c <= k; c = count(++bucket)) below += c;
    int inBucket = 0;
    for (int j = 0; j < m; ++j) {  // without branches: about one value in ten is kept
        const float a = sortScratch_[static_cast<size_t>(j)];
        sortScratch_[static_cast<size_t>(inBucket)] = a;
        inBucket += medianBucket(a) == bucket;
    }
    const auto first = sortScratch_.begin();
    std::nth_element(first, first + (k - below), first + inBucket);
    return std::max(kMadToSigma * sortScratch_[static_cast<size_t>(k - below)],
                    kMinSigmaGrey * kI32);
}

HeadPoseTracker::NormalEquations HeadPoseTracker::normalEquations(int n, double huber,
                                                                  float cosCore, double fl) const {
    // One intensityJacobian row per point; only H's 21 distinct sums are accumulated.
    double h[21] = {};
    double g6[6] = {};
    NormalEquations ne;
    for (int k = 0; k < n; ++k) {
        const size_t i = static_cast<size_t>(k);
        if (weight_[i] <= 0) continue;
        const double res = residual_[i];
        const double ares = std::abs(res);
        if (weight_[i] * weight_[i] >= cosCore) {
            ne.absSum += ares;
            ne.inliers += ares < kInlierGrey * kI32;
            ++ne.core;
        }
        const double w = weight_[i] * (ares <= huber ? 1.0 : huber / ares);
        const Vec6 J = intensityJacobian(cam_[i].cast<double>(), gx_[i], gy_[i], fl);
        // Unrolled whole, so the 27 sums stay in registers (each in the same order as a loop).
        int e = 0;
#pragma GCC unroll 6
        for (int p = 0; p < 6; ++p) {
            const double wj = w * J[p];
            g6[p] += wj * res;
#pragma GCC unroll 6
            for (int q = p; q < 6; ++q) h[e++] += wj * J[q];
        }
    }
    for (int p = 0, e = 0; p < 6; ++p) {
        ne.g(p) = g6[p];
        for (int q = p; q < 6; ++q, ++e) ne.H(p, q) = ne.H(q, p) = h[e];
    }
    return ne;
}

PoseUpdate HeadPoseTracker::registerTemplate(const Pyramid& frame, const Template& t, Pose& pose,
                                             int levelsUsed) {
    PoseUpdate result;
    const GrayView image0 = frame.level(0);
    const double f = params_.focalPx;
    const double cx = principalX(image0.width()), cy = principalY(image0.height());
    ViewLimits view;
    view.cosMax = std::cos(params_.maxNormalAngleDeg * kDeg);
    // The points that judge the fit (brightness match, inliers, residual, likeness) are the
    // ones seen within coreNormalAngleDeg: taken over the oblique ones too, which hold the
    // face's outline, a face gone from the picture matched the background at 0.69.
    view.cosCore =
        static_cast<float>(std::max(view.cosMax, std::cos(params_.coreNormalAngleDeg * kDeg)));
    const int levels = std::min(levelsUsed, frame.levels());
    const double stepTolRad = params_.stepTolDeg * kDeg, stepTolMm = params_.stepTolMm;
    for (int level = levels - 1; level >= 0; --level) {
        const double scale = 1.0 / (1 << level);
        // Coarse levels use every 2^level-th point: their pixels are that much larger.
        const LevelCamera cam{f * scale, (cx + 0.5) * scale - 0.5, (cy + 0.5) * scale - 0.5,
                              1 << level};
        const int stride = cam.stride;
        const int n = (t.count + stride - 1) / stride;
        const std::vector<int16_t>& templ = t.intensity[static_cast<size_t>(level)];
        for (int iter = 0; iter < params_.iterations; ++iter) {
            projectPoints(t, pose, cam, n);
            const auto span = [n](auto& v) { return std::span(v.data(), static_cast<size_t>(n)); };
            sampleIntensityGradients(frame.level(level), frame.gradX(level), frame.gradY(level),
                                     std::span<const Vec2f>(uv_.data(), static_cast<size_t>(n)),
                                     span(sampled_), span(gx_), span(gy_), span(valid_));
            // Geometric weights, then the template's brightness and contrast matched to the
            // image's over the visible points (so a lighting change is not a residual), then
            // residuals and their robust scale from the median.
            BrightnessMatch match;
            if (!weighAndMatch(t, pose, templ, stride, n, view, match)) break;
            int m = 0;
            const double sigma = robustResiduals(templ, stride, n, match, m);
            const double huber = params_.huberSigmas * sigma;

            const NormalEquations ne = normalEquations(n, huber, view.cosCore, cam.f);
            const Vec6 mu = -ne.H.ldlt().solve(ne.g);
            if (!mu.allFinite()) break;
            pose = compose(mu, pose);
            if (level == 0) {
                result.points = m;
                result.inlierShare = ne.core > 0 ? static_cast<double>(ne.inliers) / ne.core : 0;
                result.meanResidualGrey = ne.core > 0 ? ne.absSum / ne.core / kI32 : kNoFitGrey;
                result.correlation = match.correlation;
            }
            if (mu.head<3>().norm() < stepTolRad * stride &&
                mu.tail<3>().norm() < stepTolMm * stride)
                break;
        }
    }
    return result;
}

void HeadPoseTracker::reregister(const Pyramid& frame, const Mat3& R) {
    if (!initialised_) return;
    pose_.R = orthonormalize(R);
    current_.pose = pose_;
    sampleTemplate(frame, current_);
}

PoseUpdate HeadPoseTracker::track(const Pyramid& frame) {
    if (!initialised_) return {false, LostReason::TooFewPoints};
    Pose pose = pose_;
    PoseUpdate update = registerTemplate(frame, current_, pose, params_.levels);

    // Drift control: against the start's key frame when the head is back near its pose.
    const bool key =
        useKeyframe_ && rotationAngleDeg(pose.R, keyframe_.pose.R) < params_.keyframeNearDeg;
    if (key) {
        Pose refined = pose;
        const PoseUpdate byKey = registerTemplate(frame, keyframe_, refined,
                                                  std::min(params_.keyframeLevels, params_.levels));
        // Taken whenever it is a good registration by the LOST criteria. The key frame is
        // older than the dynamic template, so it matches the frame less well (lighting,
        // self-occlusion) even when its pose is better: requiring 0.9 of the dynamic
        // template's inlier share rejected it on most frames and the pose drifted.
        if (byKey.points >= 50 && byKey.inlierShare >= params_.minInlierShare &&
            byKey.correlation >= params_.minCorrelation &&
            byKey.meanResidualGrey <= params_.maxResidualGrey) {
            // A key frame far from the dynamic estimate may have snapped to another minimum
            // (seen on the BU clip: 20 deg in one frame); a real error is removed just as
            // well a few degrees per frame, without the avatar's head jumping.
            const Vec3 w = logSO3(refined.R * pose.R.transpose());
            const double angleDeg = w.norm() / kDeg;
            if (angleDeg > params_.maxKeyframeStepDeg) {
                const double t = params_.maxKeyframeStepDeg / angleDeg;
                refined.R = orthonormalize(expSO3(t * w) * pose.R);
                refined.T = pose.T + t * (refined.T - pose.T);
            }
            pose = refined;
            update = byKey;
            update.keyframeUsed = true;
        }
    }

    const EulerDeg e = pose.euler();
    // Most of the template out of view or turned away: the face is leaving the picture.
    const int expected = current_.count;
    if (update.points < 50 || update.points < expected * params_.minVisibleShare)
        update.reason = LostReason::TooFewPoints;
    else if (update.inlierShare < params_.minInlierShare)
        update.reason = LostReason::FewInliers;
    else if (update.meanResidualGrey > params_.maxResidualGrey)
        update.reason = LostReason::LargeResidual;
    else if (update.correlation < params_.minCorrelation)
        update.reason = LostReason::NoLikeness;
    else if (!pose.T.allFinite() || std::abs(e.yaw) > 85 || std::abs(e.pitch) > 60 ||
             std::abs(e.roll) > 60 || pose.T.z() < params_.radiusMm * 1.5 || pose.T.z() > 20000)
        update.reason = LostReason::Implausible;
    if (update.reason != LostReason::None) {
        initialised_ = false;
        return update;
    }
    update.tracked = true;
    pose_ = pose;

    // The dynamic template: the face as this frame shows it, at its estimated pose.
    current_.pose = pose_;
    sampleTemplate(frame, current_);
    return update;
}

}  // namespace am::vision
