// Face detector for the tracker's SEARCH state: HT skin blobs, then eigenface verification
// of a multi-scale set of boxes around each blob (METHOD.md section 1).
//
//   auto det = FaceDetector::load("assets/skin_ht.bin", "assets/eigenfaces.bin", {});
//   std::array<Detection, 4> found;
//   int n = det->detect(frame, found);          // best first
//   std::optional<Detection> best = det->detectBest(frame);
//
// The skin map is computed on a reduced grid (chroma resolution, further decimated so it is
// at most maskMaxWidth wide); verification reads the luma plane through an integral image
// (decimated to at most lumaMaxWidth wide). All scratch memory belongs to the detector: after
// the first call on a given frame size, detect() does not allocate. One detector is used by
// one thread at a time.
//
// Boxes are in the frame's luma pixels and follow the convention of the training data: the
// bounding box of the 68 iBUG landmarks (jaw width, brow top to chin).
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.h"
#include "core/result.h"
#include "vision/eigenface.h"
#include "vision/landmarks.h"
#include "vision/skin.h"
#include "vision/track_result.h"
#include "vision/yuv.h"

namespace am::vision {

class MotionMap;  // motion_map.h in vision/src: where a grey video moves

struct DetectorParams {
    // Skin mask width at most this many cells (chroma decimated by an integer step). 40..640.
    int maskMaxWidth = 160;
    // Pixels less saturated than this (chroma magnitude / (Y - 16)) are not skin
    // (SkinModel::setMinSaturation). 0..1; 0 is off.
    float skinMinSaturation = 0.13f;
    // A mask cell is skin when its mean P(skin) * 255 is at least this. 1..255.
    int skinThreshold = 80;
    // Radius of the square structuring element of the open then close on the mask. 0..3.
    int morphRadius = 1;
    // Smallest skin blob kept, in mask cells. 1..10000.
    int minBlobArea = 6;
    // Blob bounding boxes with height / width outside [1 / maxBlobAspect, maxBlobAspect] are
    // dropped (a face with neck is up to about 3). 1..10.
    float maxBlobAspect = 4.0f;
    // Most blobs verified per frame (largest first). 1..64.
    int maxBlobs = 12;
    // Smallest face searched, in frame pixels (width); a visitor 2 m from a 60-degree VGA
    // camera is about 45 px. 16..1000.
    int minFaceWidth = 40;
    // Face box height / width of the searched boxes. 0.8..1.4.
    float faceAspect = 1.05f;
    // Face widths searched in a blob: from minFaceFraction to maxFaceFraction of the blob's
    // smaller side (its width, or its height / faceAspect). 0.2..1 and 1..2.
    float minFaceFraction = 0.8f;
    float maxFaceFraction = 1.05f;
    // Windows start at most this many face widths below the blob's top (a face sits at the
    // top of its blob: neck, shoulders and hands come below it). 0..4.
    float maxDrop = 0.5f;
    // Ratio between successive face sizes in the multi-scale search around a blob. 1.05..1.5.
    float scaleStep = 1.15f;
    // Window step as a fraction of the face width. 0.05..0.5.
    float positionStep = 0.06f;
    // Most windows scored per blob (steps grow when a blob would need more). 10..5000.
    int maxWindowsPerBlob = 400;
    // Verification reads the luma decimated to at most this width. 160..4096.
    int lumaMaxWidth = 640;
    // Eigenfaces used, at most what the basis holds (the shipped basis has 70). 1..70.
    // Default 10, not the slides' 70: on the annotated photos K = 70 gave the same or lower
    // recall with more false detections (assets/README-vision.md, "K = 70").
    int eigenCount = 10;
    // Accept a window when DFFS (unexplained energy share) <= maxDffs ... 0..1.
    float maxDffs = 0.55f;
    // ... and its distance to the nearest template weights <= maxTemplateDistance. 0..2.
    float maxTemplateDistance = 0.70f;
    // Patches with a grey-level standard deviation below this are not faces. 0..64.
    float minContrast = 8.0f;
    // A frame without colour (mono or IR camera, grey still: fewer than 1% of chroma samples
    // off grey) has no skin. With grayFallback = 1 and a landmark verifier given to detect(),
    // the whole frame is then scanned as one blob (at most grayMaxWindows windows), up to
    // grayMaxVerified of its best windows (after non-maximum suppression) get their 68
    // landmarks fitted, and a window is a face only when the fit is a fixed point of the
    // cascade (LandmarkDetector::fixedPointDrift <= grayMaxDrift) with eyes darker than the
    // nose and cheeks (eyeContrast >= grayMinEyeContrast); its box is then the fitted
    // landmarks' box. The eigenfaces alone cannot pick the face there: on einstein.jpg his
    // face is the 121st best of 198 windows. Without a verifier a grey frame gives nothing.
    // 0 or 1; 100..20000; 1..1000; 0..1; -1..1.
    int grayFallback = 1;
    int grayMaxWindows = 3000;
    int grayMaxVerified = 256;
    float grayMaxDrift = 0.01f;
    float grayMinEyeContrast = 0.05f;
    // A verified grey window can be a part of a face: an eye, the nose and a nostril make a
    // small face to the eigenfaces and to the cascade alike. Around each of the widest
    // verified windows (kGrowAround), the best window of each scale from its own width up to
    // grayGrowFactor times it is verified too, and the widest verified face comes first.
    // 0 (off) or 1..4.
    float grayGrowFactor = 3.0f;
    // In a colourless video the moving regions (MotionMap) are the blobs. A turning head
    // moves at its outline and its features, not across its smooth cheeks: a close of this
    // radius (mask cells) joins those parts into one blob the size of the face. 0..8.
    int motionCloseRadius = 3;
    // Faces kept per skin blob (the best windows; a blob rarely holds two faces). 1..8.
    int maxFacesPerBlob = 1;
    // Detections overlapping a better one by more than this IoU are dropped. 0..1.
    float nmsIou = 0.3f;
};

// Fails naming the first field outside its range (above) and the range: "face detector:
// maxBlobs 0 outside 1..64".
Status validate(const DetectorParams& params);

// Sets one parameter by its field name (e.g. "skinThreshold", "maxDffs") from text, for
// config files and the tools; fails naming the key when it is unknown or the value is
// not a number.
Status setDetectorParam(DetectorParams& params, std::string_view key, std::string_view value);

struct Detection {
    Box box;
    float score = 0;  // 0..1, higher is more face-like
};

class FaceDetector {
public:
    FaceDetector() = default;

    static Result<FaceDetector> load(const std::string& skinPath, const std::string& eigenPath,
                                     const DetectorParams& params);
    static Result<FaceDetector> create(SkinModel skin, Eigenfaces eigen,
                                       const DetectorParams& params);

    // Writes up to out.size() faces, best first (the faces a colourless frame's whole-frame
    // scan verified: the widest first); returns how many. `verifier` (optional)
    // checks the windows of a colourless frame (DetectorParams::grayFallback). In a video,
    // `motion` (optional, updated with the frame) gives a colourless frame its blobs: the
    // moving regions are searched as skin blobs are, and the whole frame only when nothing
    // moves.
    int detect(const YuvView& frame, std::span<Detection> out, LandmarkDetector* verifier = nullptr,
               const MotionMap* motion = nullptr);
    std::optional<Detection> detectBest(const YuvView& frame, LandmarkDetector* verifier = nullptr,
                                        const MotionMap* motion = nullptr);
    // detect() leaving out the blobs of `face` (a face already tracked): the other faces in
    // the picture. In a colour frame, its skin blobs; in a colourless one (with the verifier
    // that tells it so, as detect()), where the video moves. A grey frame that does not move
    // elsewhere gives none: it is never scanned whole here.
    int detectElsewhere(const YuvView& frame, std::span<Detection> out, const Box& face,
                        LandmarkDetector* verifier = nullptr, const MotionMap* motion = nullptr);

    // Scores one box of a frame (for tests and tools): the same resampling and distances
    // the detector uses.
    EigenScore verify(const YuvView& frame, const Box& box);

    const DetectorParams& params() const { return params_; }
    const SkinModel& skin() const { return skin_; }
    const Eigenfaces& eigenfaces() const { return eigen_; }
    // Inspection of the last detect(): skin probability map, cleaned mask, blob boxes
    // (frame pixels) and the number of windows scored.
    const GrayImage& skinMap() const { return prob_; }
    const GrayImage& skinMask() const { return mask_; }
    std::span<const Box> blobs() const { return blobBoxes_; }
    int windowsScored() const { return windowsScored_; }
    // Whether the last detect() found no skin in a colourless frame, so that its candidates
    // are where the video moves or the whole-frame scan's, not skin blobs.
    bool lastFrameColourless() const { return colourless_; }

private:
    struct Blob {
        int minX, minY, maxX, maxY, area;
    };
    struct Candidate {
        BoxF box;  // luma pixels of the (decimated) verification image
        float score;
    };

    int detect(const YuvView& frame, std::span<Detection> out, LandmarkDetector* verifier,
               const MotionMap* motion, const Box* elsewhere);
    void prepareLuma(const YuvView& frame);
    void buildMask();
    // Open then close of mask_ (DetectorParams::morphRadius).
    void cleanMask();
    void findBlobs();
    // The motion map's blobs as the frame's blobs; false when nothing moves.
    bool useMotion(const MotionMap& motion);
    bool achromatic(const YuvView& frame) const;
    // The blob's windows into kept_. grow > 0: the windows of a face that may be larger
    // than b (up to grow times), the best of each scale kept.
    void searchBlob(const BoxF& b, float minW, int maxWindows, bool wholeFrame, float grow = 0);
    // Grows the widest verified grey windows (grayGrowFactor).
    void growGrey(GrayView luma, LandmarkDetector& verifier, float minW);
    // Keeps the grey frame's windows in kept_ (from `from` on) whose landmarks verify
    // (grayFallback).
    void verifyGrey(GrayView luma, LandmarkDetector& verifier, size_t from = 0);
    bool scoreWindow(const BoxF& box, float& score);
    // kept_ widest first (the nearest face), equal widths by score.
    void sortWidestFirst();
    static constexpr size_t kGrowAround = 4;
    static float iou(const BoxF& a, const BoxF& b);
    // c's centre inside k, or IoU above nmsIou.
    bool overlaps(const BoxF& c, const BoxF& k) const;
    bool overlapsKept(const BoxF& c, size_t from) const;

    DetectorParams params_;
    SkinModel skin_;
    Eigenfaces eigen_;

    // Scratch, reused across calls.
    GrayImage prob_, mask_, tmp_, luma_;
    IntegralImage integral_;
    std::vector<int> labels_, parent_;
    std::vector<Blob> blobList_;
    std::vector<Box> blobBoxes_;
    std::vector<Candidate> candidates_, kept_;
    std::vector<float> patch_, weights_;
    Shape68 shape_, refit_;
    int maskStep_ = 1;    // chroma pixels per skin mask cell
    int maskCellPx_ = 2;  // luma pixels per cell of mask_ (skin or motion)
    int lumaScale_ = 1;   // frame luma pixels per verification pixel
    int windowsScored_ = 0;
    bool colourless_ = false;
};

}  // namespace am::vision
