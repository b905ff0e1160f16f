// Where a grey video moves: the SEARCH state's region prior when a frame has no colour (a
// mono or IR camera), in place of the skin blobs. A kiosk's camera is fixed, so its
// background is still and a visitor, who turns, nods or walks in, is what changes between
// frames.
//
//   MotionMap motion;
//   motion.update(frame.y, 4, frame.timestampUs);   // every SEARCH frame
//   if (motion.ready()) detector.detect(frame, found, &landmarks, &motion);
//
// The luma is averaged over cell x cell blocks (which takes most of the sensor noise out)
// and compared with the previous frame's; each cell keeps a decaying maximum of its absolute
// change (the motion energy), so a face that moved a few frames ago stays marked while it
// holds still for a moment. A cell moves when its energy is well above the frame's
// noise, estimated as the median energy (most of a kiosk's picture is still background).
// Frames further apart than maxGapUs (the tracker held the face in between, or frames were
// lost) start the map again. Allocation-free once it has held a frame of the size.
#pragma once

#include <cstdint>
#include <vector>

#include "core/image.h"

namespace am::vision {

// The tracker uses the defaults; a test may set others.
struct MotionParams {
    // Energy kept per frame (at 30 fps, 0.9 halves it in about 0.2 s).
    float decay = 0.9f;
    // A cell moves when its energy exceeds noiseFactor x the median energy + floorLevels
    // grey levels.
    float noiseFactor = 3.0f;
    float floorLevels = 2.0f;
    // Frames compared before the map is used.
    int minFrames = 3;
    // Frames further apart than this restart the map.
    int64_t maxGapUs = 200'000;
};

class MotionMap {
public:
    explicit MotionMap(const MotionParams& params = {}) : params_(params) {}

    // Forgets every frame.
    void reset();
    // Adds a frame: luma averaged over cell x cell blocks (cell >= 1).
    void update(GrayView luma, int cell, int64_t timestampUs);
    // Enough frames compared for mask() to mean something.
    bool ready() const { return compared_ >= params_.minFrames; }
    // 1 where the picture moves, 0 elsewhere; one entry per cell.
    const GrayImage& mask() const { return mask_; }
    int cell() const { return cell_; }
    int framesCompared() const { return compared_; }

private:
    void buildMask();

    MotionParams params_;
    Image<uint16_t> previous_, energy_;  // block means and energies, 1/16 grey level
    std::vector<uint32_t> columnSums_;   // a block row's column sums (update's scratch)
    GrayImage mask_;
    int cell_ = 0, compared_ = 0;
    int64_t lastUs_ = 0;
    bool havePrevious_ = false;
};

}  // namespace am::vision
