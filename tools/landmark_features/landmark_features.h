// The feature points of a model that names none (avatar-tool prepare-avatar without marker
// nodes or --features): the head drawn frontally (render/avatar_frontal.h), the project's
// 68-point landmark cascade fitted from start boxes across the head's projected box (the best
// settled fit wins), its points mapped to the 17 feature points (vision::featurePoints), and
// each point's frontal ray cast back onto the mesh.
//
// The face detector is not used: its skin table and eigenfaces are trained on photos, and on
// the shipped heads' pictures it finds the built-in head only (the mannequin's distance from
// face space is above the detector's bound, and loosened, its box starts at the hairline; its
// grey path finds neither the mannequin nor the cartoon). The picture shows the head alone, so
// where the face can be is known.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/features.h"
#include "core/image.h"
#include "core/result.h"
#include "render/avatar_asset.h"
#include "render/avatar_frontal.h"
#include "vision/landmarks.h"

namespace am::tool {

// The frontal picture's side, px. The head's box fills 90 % of it, so the face (the 68
// landmarks' box, jaw to jaw) comes out 130 px wide on the built-in head (its neck makes the
// box tall) and 285 px on the mannequin: above the cascade's 64 px crop, which then averages
// pixels down rather than interpolating them up.
inline constexpr int kFrontalPictureSide = 400;

struct LandmarkFeatures {
    render::FeatureMap features;
    render::FrontalView view;
    RgbImage picture;       // what the cascade saw
    vision::Box face;       // the start box of the fit kept, picture pixels
    vision::Shape68 shape;  // the fitted landmarks, picture pixels
    std::array<Eigen::Vector2f, kFeatureCount> points;  // the 17, picture pixels
    std::vector<render::FrontalHit> hits;               // core/features.h order
    float drift = 0;        // LandmarkDetector::fixedPointDrift of the fit
    float eyeContrast = 0;  // vision::eyeContrast of the fit
    int windows = 0;        // start boxes tried
    bool fitted = false;    // the fields from `face` on are set
};

// The frontal picture of the mesh, the view it was drawn through and nothing found yet.
LandmarkFeatures frontalPicture(const render::AvatarAsset& mesh);

// Fits the face in found.picture, its landmarks and casts the feature points onto the
// mesh, filling in the rest of `found`. Fails with one line naming `name` and what was not
// found (no face in the picture, no ray onto the mesh); the picture stays for a look.
Status fitLandmarks(const render::AvatarAsset& mesh, vision::LandmarkDetector& landmarks,
                    const std::string& name, LandmarkFeatures& found);

// The picture with the face box (white), the 68 points (green) and the 17 feature points
// (red), for --landmarks-png; the bare picture when fitLandmarks() found no face.
RgbImage drawLandmarkFit(const LandmarkFeatures& found);

}  // namespace am::tool
