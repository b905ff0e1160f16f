#include "vision/tracker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include "feature_tracker.h"
#include "head_pose.h"
#include "landmark_pose.h"
#include "motion_map.h"
#include "pyramid.h"

namespace am::vision {
namespace {

// Detector candidates tried per SEARCH frame at most.
constexpr size_t kMaxCandidates = 4;
// A takeover's candidates: detections at least this share of the tracked box's width.
constexpr double kTakeoverPrefilter = 0.8;
// The settled fit (TrackerParams::maxStartDrift): the box scales tried about a candidate's
// centre, the refits at most, and how near in width a first fit is the settled fit's size.
constexpr double kStartScales[] = {1.0, 0.8, 1.25};
constexpr int kMaxRefits = 6;
constexpr double kSameSize = 0.15;

bool centreInside(const Box& inner, const Box& outer) {
    const int x = inner.x + inner.w / 2, y = inner.y + inner.h / 2;
    return x >= outer.x && x < outer.x + outer.w && y >= outer.y && y < outer.y + outer.h;
}

Box scaledAbout(const Box& b, double scale) {
    const int w = static_cast<int>(std::lround(b.w * scale));
    const int h = static_cast<int>(std::lround(b.h * scale));
    return Box{b.x + (b.w - w) / 2, b.y + (b.h - h) / 2, w, h};
}

HeadPoseParams headPoseParams(const TrackerParams& p) {
    HeadPoseParams h = p.headPose;
    h.focalPx = p.focalPx;
    h.radiusMm = p.headRadiusMm;
    return h;
}

// The box a frontal start places the cylinder in: as wide and tall as the fitted landmarks'
// box (the convention HeadPoseParams::faceWidthShare is measured in; the skin and detector
// boxes come out about 10 % narrower), centred across on the face's midline (nose ridge, lips,
// chin: the plane of symmetry, which holds the axis the head turns about) and at the height of
// `box`. The box's own centre is off that line on a face that looks slightly aside or whose
// jaw outline is not symmetric, and the cylinder then reads that offset as yaw.
Box frontalStartBox(const Shape68& shape, const Box& box) {
    constexpr std::array<int, 10> kMidline = {27, 28, 29, 30, 33, 51, 57, 62, 66, 8};
    float midX = 0;
    for (const int i : kMidline) midX += shape[static_cast<size_t>(i)].x();
    midX /= static_cast<float>(kMidline.size());
    const Box face = shapeBox(shape);
    return Box{static_cast<int>(std::lround(midX)) - face.w / 2, box.y + box.h / 2 - face.h / 2,
               face.w, face.h};
}

}  // namespace

// Everything the tracker holds between frames, allocated once by create(); process()
// allocates nothing once warmed up.
class Tracker::Impl {
public:
    Impl(const TrackerParams& params, FaceDetector detector, LandmarkDetector landmarks);

    const TrackResult& process(const YuvView& frame, uint64_t sequence);
    void requestReinit() { reinit_ = true; }
    const TrackerParams& params() const { return params_; }
    void setFocalPx(double focalPx);

private:
    void search(const YuvView& frame);
    // Adds the frame's luma to the motion map.
    void updateMotion(const YuvView& frame);
    // Starts the head on the first of `found` whose landmarks settle (a colour frame's, see
    // maxStartDrift), else on the first whose one fit verifies; false when none does.
    bool startOn(const YuvView& frame, std::span<const Detection> found, bool colour);
    // The fit to start from in `box` when one settles there (TrackerParams::maxStartDrift),
    // left in `out`; false when none does.
    bool settledFit(GrayView grey, const Box& box, Shape68& out);
    void track(int64_t timestampUs);
    // The takeover check (TrackerParams::takeoverCheckMs) of a tracked frame.
    void checkTakeover(const YuvView& frame);
    bool startHead(GrayView grey, Box& box, bool fitted);
    // The landmark check of re-registration (TrackerParams, tracker.h); false when the two disagree
    // wildly.
    bool checkLandmarks(GrayView grey, int64_t timestampUs);
    const Pyramid& current() const { return pyramids_[cur_]; }
    // The face box of the tracked head: the initial box moved and scaled with the head's
    // projected centre and depth.
    Box projectedBox() const;
    // The detector's box narrowed to the face's skin at cheek height (see the definition).
    Box fitToSkin(const Box& box, int frameWidth) const;

    TrackerParams params_;
    FaceDetector detector_;
    LandmarkDetector landmarks_;
    MotionMap motion_;  // where a colourless SEARCH video moves
    FeatureTracker features_;
    Shape68 shape_{};      // the last landmark check's fit
    Pyramid pyramids_[2];  // this frame's and the last one's (feature LK runs between them)
    int cur_ = 0;
    int64_t lastUs_ = 0;
    PyramidParams pyramidParams_;
    HeadPoseTracker head_;
    Box initBox_;
    Vec3 initT_ = Vec3::Zero();
    TrackResult result_;
    uint64_t framesInSearch_ = 0;
    int64_t lastLandmarkUs_ = 0;
    int wildDisagreements_ = 0;
    int disagreements_ = 0;  // landmark checks running beyond keyframeReleaseDeg, one way
    int disagreeSide_ = 0;   // the way: the landmarks' yaw above (1) or below (-1) the model's
    bool landmarksValid_ = false;
    Mat3 landmarkOffset_ = Mat3::Identity();  // the landmarks' pose times this is the model's frame
    bool reinit_ = false;
    // The takeover's candidate: where it was last seen and since when (-1: none).
    Box takeoverBox_;
    int64_t takeoverSinceUs_ = -1;
    int64_t lastTakeoverCheckUs_ = 0;
    Shape68 candidateShape_{};
    Shape68 firstShape_{}, trialShape_{}, refitShape_{};  // settledFit's
    bool firstFitted_ = false;  // firstShape_ is the last settledFit's fit in the box itself
};

Result<std::unique_ptr<Tracker>> Tracker::create(const std::string& assetsDir,
                                                 const TrackerParams& params) {
    if (Status st = validate(params); !st) return Error{st.error()};
    auto detector = FaceDetector::load(assetsDir + "/skin_ht.bin", assetsDir + "/eigenfaces.bin",
                                       params.detector);
    if (!detector) return Error{"tracker: " + detector.error()};
    auto landmarks = LandmarkDetector::load(assetsDir + "/landmarks.bin");
    if (!landmarks) return Error{"tracker: " + landmarks.error()};
    return std::unique_ptr<Tracker>(
        new Tracker(std::make_unique<Impl>(params, std::move(*detector), std::move(*landmarks))));
}

Tracker::Tracker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Tracker::~Tracker() = default;

const TrackResult& Tracker::process(const YuvView& frame, uint64_t sequence) {
    return impl_->process(frame, sequence);
}
void Tracker::requestReinit() {
    impl_->requestReinit();
}
const TrackerParams& Tracker::params() const {
    return impl_->params();
}
void Tracker::setFocalPx(double focalPx) {
    impl_->setFocalPx(focalPx);
}

Tracker::Impl::Impl(const TrackerParams& params, FaceDetector detector, LandmarkDetector landmarks)
    : params_(params),
      detector_(std::move(detector)),
      landmarks_(std::move(landmarks)),
      features_(params.features),
      head_(headPoseParams(params)) {
    pyramidParams_.maxLevel = std::max(0, head_.params().levels - 1);
    pyramidParams_.gradients = true;
}

void Tracker::Impl::setFocalPx(double focalPx) {
    params_.focalPx = focalPx;
    head_ = HeadPoseTracker(headPoseParams(params_));
}

const TrackResult& Tracker::Impl::process(const YuvView& frame, uint64_t sequence) {
    if (reinit_) {
        reinit_ = false;
        head_.reset();
        features_.reset();
        result_ = TrackResult{};
        framesInSearch_ = 0;
    }
    result_.captureUs = frame.timestampUs;
    result_.sequence = sequence;
    result_.lostReason = "";
    result_.newVisitor = false;
    if (head_.initialised()) {
        cur_ = 1 - cur_;
        if (Status st = pyramids_[cur_].build(frame.y, pyramidParams_); !st) {
            head_.reset();
            features_.reset();
            result_.state = TrackState::Lost;
            result_.lostReason = "empty frame";
            framesInSearch_ = 0;
            return result_;
        }
        track(frame.timestampUs);
        if (result_.state == TrackState::Track) {
            // A grey camera's tracked frames keep the motion map, where its takeover check
            // looks for a newcomer (a colour frame's check looks at the skin).
            if (params_.takeoverCheckMs > 0 && detector_.lastFrameColourless()) updateMotion(frame);
            checkTakeover(frame);
        }
    } else {
        search(frame);
    }
    return result_;
}

void Tracker::Impl::search(const YuvView& frame) {
    result_.state = TrackState::Search;
    // Every SEARCH frame goes into the motion map (a grey frame's blobs).
    updateMotion(frame);
    // The detector is the expensive part of SEARCH: run it on every detectEvery-th frame
    // and keep its last answer in between.
    if (framesInSearch_++ % static_cast<uint64_t>(params_.detectEvery) != 0) return;
    std::array<Detection, kMaxCandidates> found;
    const int n = detector_.detect(frame, found, &landmarks_, &motion_);
    result_.face = n > 0 ? found[0].box : Box{};
    result_.confidence = n > 0 ? found[0].score : 0;
    if (n == 0) return;
    if (!pyramids_[cur_].build(frame.y, pyramidParams_)) return;
    if (!startOn(frame, std::span<const Detection>(found.data(), static_cast<size_t>(n)),
                 !detector_.lastFrameColourless()))
        result_.confidence = 0;
}

void Tracker::Impl::updateMotion(const YuvView& frame) {
    // At the skin mask's resolution.
    const int maxCells = std::max(1, params_.detector.maskMaxWidth);
    motion_.update(frame.y, std::max(1, (frame.y.width() + maxCells - 1) / maxCells),
                   frame.timestampUs);
}

bool Tracker::Impl::settledFit(GrayView grey, const Box& box, Shape68& out) {
    const auto settled = [&](const Shape68& shape, float drift) {
        return drift <= params_.maxStartDrift && centreInside(shapeBox(shape), box) &&
               eyeContrast(grey, shape) >= params_.minEyeContrast;
    };
    bool found = false;
    firstFitted_ = false;
    float best = 0;
    for (double scale : kStartScales) {
        if (!landmarks_.fit(grey, scaledAbout(box, scale), trialShape_)) continue;
        if (scale == 1.0) {
            firstShape_ = trialShape_;
            firstFitted_ = true;
        }
        float drift = std::numeric_limits<float>::infinity();
        for (int k = 0; k < kMaxRefits; ++k) {
            drift = landmarks_.fixedPointDrift(grey, trialShape_, refitShape_);
            if (!std::isfinite(drift)) break;
            // A fit in the candidate's own box that is settled already is taken as it is.
            if (k == 0 && scale == 1.0 && settled(trialShape_, drift)) {
                out = trialShape_;
                return true;
            }
            trialShape_ = refitShape_;
            if (drift <= params_.maxStartDrift) break;
        }
        // The first of equally settled fits (the candidate's own box before the others).
        if (!settled(trialShape_, drift) || (found && drift >= best)) continue;
        best = drift;
        out = trialShape_;
        found = true;
    }
    // Refits of a turned face move its points toward the cascade's near-frontal mean, so the
    // settled fit loses the turn the first fit saw: where the candidate's own first fit is
    // the settled fit's size, the window was right and that first fit is the start's.
    if (found && firstFitted_ && eyeContrast(grey, firstShape_) >= params_.minEyeContrast) {
        const double ratio =
            static_cast<double>(shapeBox(firstShape_).w) / std::max(1, shapeBox(out).w);
        if (std::abs(ratio - 1) <= kSameSize) out = firstShape_;
    }
    return found;
}

bool Tracker::Impl::startOn(const YuvView& frame, std::span<const Detection> found, bool colour) {
    // The candidates best first. In a colour frame, the first whose landmarks settle on it
    // (settledFit) is a face; the skin model and the eigenfaces also let chins, necks and
    // walls through, whose fits keep wandering. Where none settles (a face turned beyond the
    // cascade's near-frontal training, whose fit moves on toward the frontal mean; or a
    // colourless frame's boxes, which frame where the video moves rather than the face), the
    // first whose one fit in its box has eyes darker than its nose and cheeks is taken.
    // The candidates' fits in their own boxes, made by settledFit, are the fallback's too.
    const size_t n = std::min(found.size(), kMaxCandidates);
    std::array<Shape68, kMaxCandidates> ownFits;
    std::array<bool, kMaxCandidates> ownFitted{};
    Box box;
    bool fitted = false, started = false;
    for (size_t i = 0; colour && i < n && !started; ++i) {
        box = fitToSkin(found[i].box, frame.y.width());
        fitted = settledFit(frame.y, box, shape_);
        if (firstFitted_) ownFits[i] = firstShape_;
        ownFitted[i] = firstFitted_;
        started = fitted && startHead(frame.y, box, true);
        if (started) result_.confidence = found[i].score;
    }
    for (size_t i = 0; i < n && !started; ++i) {
        box = fitToSkin(found[i].box, frame.y.width());
        if (ownFitted[i]) shape_ = ownFits[i];
        fitted = ownFitted[i] || static_cast<bool>(landmarks_.fit(frame.y, box, shape_));
        if (fitted && eyeContrast(frame.y, shape_) < params_.minEyeContrast) continue;
        started = startHead(frame.y, box, fitted);
        if (started) result_.confidence = found[i].score;
    }
    if (!started) return false;
    initBox_ = box;
    landmarksValid_ = fitted;
    lastLandmarkUs_ = frame.timestampUs;
    wildDisagreements_ = 0;
    disagreements_ = 0;
    initT_ = head_.pose().T;
    result_.face = box;
    result_.state = TrackState::Track;
    result_.pose = head_.pose();
    lastUs_ = frame.timestampUs;
    lastTakeoverCheckUs_ = frame.timestampUs;
    takeoverSinceUs_ = -1;
    features_.reset();
    if (fitted && features_.init(current(), head_, featurePoints(shape_))) {
        features_.initial(result_.features);
    } else {
        for (FeaturePoint& p : result_.features) p = FeaturePoint{};
    }
    return true;
}

namespace {

// Two boxes are one face's when either's centre lies inside the other.
bool sameFace(const Box& a, const Box& b) {
    return centreInside(b, a) || centreInside(a, b);
}

}  // namespace

void Tracker::Impl::checkTakeover(const YuvView& frame) {
    const int64_t t = frame.timestampUs;
    if (params_.takeoverCheckMs <= 0 ||
        t - lastTakeoverCheckUs_ < static_cast<int64_t>(params_.takeoverCheckMs) * 1000)
        return;
    lastTakeoverCheckUs_ = t;
    const Box tracked = result_.face;
    std::array<Detection, kMaxCandidates> found;
    const int n = detector_.detectElsewhere(frame, found, tracked, &landmarks_, &motion_);
    const Detection* nearer = nullptr;
    // The skin and detector boxes are 10-30 % off a face's width either way: candidates are
    // taken loosely here and measured by their landmarks below.
    for (int i = 0; i < n; ++i) {
        const Detection& d = found[static_cast<size_t>(i)];
        if (d.box.w < kTakeoverPrefilter * tracked.w || sameFace(d.box, tracked)) continue;
        if (!nearer || d.box.w > nearer->box.w) nearer = &d;
    }
    if (!nearer) {
        takeoverSinceUs_ = -1;
        return;
    }
    // The same newcomer as at the last check, or a new one from now.
    if (takeoverSinceUs_ < 0 || !sameFace(nearer->box, takeoverBox_)) takeoverSinceUs_ = t;
    takeoverBox_ = nearer->box;
    if (t - takeoverSinceUs_ < static_cast<int64_t>(params_.takeoverAfterMs) * 1000) return;
    // A face that has stayed. Before the tracked face is let go, the newcomer's fitted
    // landmarks must be a face's (eyes darker than nose and cheeks, as at a start) and their
    // box, the tracked box's convention, takeoverSizeRatio times the tracked face's width.
    const Box box = fitToSkin(nearer->box, frame.y.width());
    if (!landmarks_.fit(frame.y, box, candidateShape_) ||
        eyeContrast(frame.y, candidateShape_) < params_.minEyeContrast ||
        shapeBox(candidateShape_).w < params_.takeoverSizeRatio * tracked.w)
        return;
    head_.reset();
    features_.reset();
    const Detection newcomer = *nearer;
    if (startOn(frame, std::span<const Detection>(&newcomer, 1), true)) {
        result_.newVisitor = true;
        return;
    }
    for (FeaturePoint& p : result_.features) p = FeaturePoint{};
    result_.state = TrackState::Lost;
    result_.lostReason = "a new visitor's face could not be started on";
    result_.confidence = 0;
    framesInSearch_ = 0;
}

// The head model starts at the pose of the fitted landmarks (a visitor who walks in turned
// starts turned), on the cylinder placed by them; nearer frontal, frontal on the landmarks'
// midline (frontalStartBox); without landmarks, frontal in the box. `box` becomes the face box
// the tracked box moves from.
bool Tracker::Impl::startHead(GrayView grey, Box& box, bool fitted) {
    if (fitted) {
        const Box face = shapeBox(shape_);
        const bool inside = face.x >= 0 && face.y >= 0 && face.x + face.w <= grey.width() &&
                            face.y + face.h <= grey.height();
        const double cx = (grey.width() - 1) * 0.5, cy = (grey.height() - 1) * 0.5;
        LandmarkPose lp;
        if (inside && poseFromLandmarks(shape_, params_.focalPx, cx, cy, lp)) {
            const EulerDeg e = lp.pose.euler();
            const double turnedDeg = logSO3(lp.pose.R).norm() * 180 / M_PI;
            const bool turned = turnedDeg >= params_.minTurnedStartDeg;
            if (turned && std::abs(e.yaw) <= params_.maxStartYawDeg &&
                std::abs(e.pitch) <= params_.maxStartTiltDeg &&
                std::abs(e.roll) <= params_.maxStartTiltDeg &&
                head_.init(current(), lp.face, kMeanFaceSizeMm)) {
                box = face;
                landmarkOffset_ = Mat3::Identity();
                return true;
            }
            const Box start = frontalStartBox(shape_, box);
            if (!turned && head_.init(current(), start)) {
                // Frontal: the landmarks' own reading of this frame is the reference they
                // are compared with from now on.
                box = start;
                landmarkOffset_ = lp.pose.R.transpose();
                return true;
            }
        }
    }
    landmarkOffset_ = Mat3::Identity();
    return static_cast<bool>(head_.init(current(), box));
}

void Tracker::Impl::track(int64_t timestampUs) {
    const PoseUpdate update = head_.track(current());
    if (!update.tracked) {
        head_.reset();
        features_.reset();
        for (FeaturePoint& p : result_.features) p = FeaturePoint{};
        result_.state = TrackState::Lost;
        result_.lostReason = toString(update.reason);
        result_.confidence = 0;
        framesInSearch_ = 0;  // the detector runs on the next frame
        return;
    }
    if (!checkLandmarks(current().level(0), timestampUs)) {
        head_.reset();
        features_.reset();
        for (FeaturePoint& p : result_.features) p = FeaturePoint{};
        result_.state = TrackState::Lost;
        result_.lostReason = "the landmarks and the head model disagree";
        result_.confidence = 0;
        framesInSearch_ = 0;
        return;
    }
    result_.state = TrackState::Track;
    result_.pose = head_.pose();
    result_.face = projectedBox();
    result_.confidence = static_cast<float>(std::clamp(update.correlation, 0.0, 1.0));
    // A camera's clock may stall or jump: the filters see a sane step either way.
    const double dtS = std::clamp(static_cast<double>(timestampUs - lastUs_) * 1e-6, 1e-3, 0.5);
    lastUs_ = timestampUs;
    features_.track(pyramids_[1 - cur_], current(), head_, dtS, result_.features);
}

namespace {

// The box of the mean face's landmarks projected at `meanFace` (empty when it is behind the
// camera).
Box projectedMeanFaceBox(const Pose& meanFace, double f, double cx, double cy) {
    Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
    for (const Eigen::Vector3f& p : kMeanFace68) {
        const Vec3 X = meanFace.toCamera(p.cast<double>());
        if (X.z() <= 1) return Box{};
        const Eigen::Vector2d uv = HeadPoseTracker::project(X, f, cx, cy);
        lo = lo.cwiseMin(uv);
        hi = hi.cwiseMax(uv);
    }
    return Box{static_cast<int>(lo.x()), static_cast<int>(lo.y()),
               static_cast<int>(hi.x() - lo.x()), static_cast<int>(hi.y() - lo.y())};
}

}  // namespace

bool Tracker::Impl::checkLandmarks(GrayView grey, int64_t timestampUs) {
    if (timestampUs - lastLandmarkUs_ < static_cast<int64_t>(params_.landmarkIntervalMs) * 1000)
        return true;
    lastLandmarkUs_ = timestampUs;
    // Where the last fit was (the cascade's own fixed point follows the face better than the
    // mean face at the model's pose), else where the model puts the mean face.
    const Pose& head = head_.pose();
    const Pose meanFace{head.R, head.T / head_.faceScale() - head.R * kMeanFaceCentreMm};
    const double f = params_.focalPx, cx = (grey.width() - 1) * 0.5, cy = (grey.height() - 1) * 0.5;
    const Box box = landmarksValid_ ? shapeBox(shape_) : projectedMeanFaceBox(meanFace, f, cx, cy);
    landmarksValid_ = false;
    if (box.w <= 0 || box.x < 0 || box.y < 0 || box.x + box.w > grey.width() ||
        box.y + box.h > grey.height())
        return true;
    if (!landmarks_.fit(grey, box, shape_)) return true;
    LandmarkPose lp;
    if (!fitLandmarkPose(shape_, f, cx, cy, lp, {}, &meanFace)) return true;
    landmarksValid_ = true;
    const Mat3 byLandmarksR = lp.pose.R * landmarkOffset_;
    const double disagreeDeg = logSO3(byLandmarksR * head.R.transpose()).norm() * 180 / M_PI;
    wildDisagreements_ = disagreeDeg > params_.lostDisagreeDeg ? wildDisagreements_ + 1 : 0;
    if (wildDisagreements_ >= 3) return false;
    // Well conditioned where the landmarks themselves see the face frontal.
    const EulerDeg seen = lp.pose.euler();
    if (std::abs(seen.yaw) > params_.reregisterMaxYawDeg ||
        std::abs(seen.pitch) > params_.reregisterMaxPitchDeg)
        return true;
    const EulerDeg byLandmarks = Pose{byLandmarksR, Vec3::Zero()}.euler(), byModel = head.euler();
    const Mat3 target =
        Pose::fromEuler({byLandmarks.yaw, byModel.pitch, byLandmarks.roll}, Vec3::Zero()).R;
    const Vec3 w = logSO3(target * head.R.transpose());
    const double angleDeg = w.norm() * 180 / M_PI;
    if (angleDeg <= params_.reregisterDeadbandDeg) {
        // They agree: nothing to pull, and the key frame holds again.
        disagreements_ = 0;
        head_.useKeyframe(true);
        return true;
    }
    // A fit still on its way to the cascade's frontal mean neither pulls nor counts as a
    // disagreement (tested only here: a refit costs as much as the fit). A fit whose own box
    // is not a face box inside the picture is not refitted (a failed fit writes its error).
    const Box own = shapeBox(shape_);
    if (own.w < 8 || own.h < 8 || own.x < 0 || own.y < 0 || own.x + own.w > grey.width() ||
        own.y + own.h > grey.height() ||
        !(landmarks_.fixedPointDrift(grey, shape_, refitShape_) <= params_.reregisterMaxDrift))
        return true;
    // The start's key frame holds the model near the start pose; when the landmarks keep
    // disagreeing, that hold is what keeps the model from following them.
    const int side = byLandmarks.yaw > byModel.yaw ? 1 : -1;
    disagreements_ = angleDeg > params_.keyframeReleaseDeg
                         ? (side == disagreeSide_ ? disagreements_ + 1 : 1)
                         : 0;
    disagreeSide_ = side;
    head_.useKeyframe(disagreements_ < params_.keyframeReleaseChecks);
    const double stepDeg =
        std::min(params_.reregisterGain * angleDeg, params_.reregisterMaxStepDeg);
    head_.reregister(current(), expSO3(w * (stepDeg / angleDeg)) * head.R);
    return true;
}

// The head model's size comes from the box width, so the box must span the face from cheek
// to cheek (the 68-landmark convention it is tuned to), but the detector's best window may
// hold a margin of background (about 1.35 face widths on the BU clip, 1.1 on the synthetic
// head). The skin mask knows where the face ends: the median width of the skin run through
// the box centre over the cheek rows (35-65 % of the height) gives the face's width and
// centre; the box keeps its vertical centre and aspect. Boxes whose skin is not found, or
// spans under half or over the whole box, are kept as they are.
Box Tracker::Impl::fitToSkin(const Box& box, int frameWidth) const {
    const GrayImage& mask = detector_.skinMask();
    if (mask.empty() || box.w <= 0) return box;
    const int cell = std::max(1, frameWidth / mask.width());
    const int mx0 = std::max(0, box.x / cell),
              mx1 = std::min(mask.width() - 1, (box.x + box.w) / cell);
    const int cx = std::clamp((box.x + box.w / 2) / cell, mx0, mx1);
    int widths[64], centres[64], n = 0;
    for (int k = 0; k < 64 && n < 64; ++k) {
        const int y = (box.y + box.h * (35 + k * 30 / 63) / 100) / cell;
        if (y < 0 || y >= mask.height()) continue;
        const uint8_t* row = mask.row(y);
        if (!row[cx]) continue;
        int l = cx, r = cx;
        while (l > mx0 && row[l - 1]) --l;
        while (r < mx1 && row[r + 1]) ++r;
        widths[n] = (r - l + 1) * cell;
        centres[n] = (l + r + 1) * cell / 2;
        ++n;
    }
    if (n < 8) return box;
    std::nth_element(widths, widths + n / 2, widths + n);
    std::nth_element(centres, centres + n / 2, centres + n);
    const int w = widths[n / 2];
    if (w < box.w / 2 || w >= box.w) return box;
    const int h = box.h * w / box.w;
    return Box{centres[n / 2] - w / 2, box.y + (box.h - h) / 2, w, h};
}

Box Tracker::Impl::projectedBox() const {
    const Vec3& T = head_.pose().T;
    const Vec3& T0 = initT_;
    if (T.z() <= 1 || T0.z() <= 1) return initBox_;
    const double f = head_.params().focalPx;
    const double scale = T0.z() / T.z();
    const double dx = f * (T.x() / T.z() - T0.x() / T0.z());
    const double dy = f * (T.y() / T.z() - T0.y() / T0.z());
    const double cx = initBox_.x + 0.5 * initBox_.w + dx, cy = initBox_.y + 0.5 * initBox_.h + dy;
    const double w = initBox_.w * scale, h = initBox_.h * scale;
    return Box{static_cast<int>(std::lround(cx - 0.5 * w)),
               static_cast<int>(std::lround(cy - 0.5 * h)), static_cast<int>(std::lround(w)),
               static_cast<int>(std::lround(h))};
}

}  // namespace am::vision
