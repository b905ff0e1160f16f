#include "landmark_features.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "vision/skin.h"

namespace am::tool {
namespace {

using Vec2f = render::Vec2f;
using Vec3f = render::Vec3f;

// The fit's start boxes: squares centred across the head's box, from kStartMinWidth to
// kStartMaxWidth of its width in steps of kStartScaleStep, at every kStartPositionStep of their
// width from its top to its bottom. The cascade's passes settle on the same face from a wide
// range of starts (on the mannequin, starts 180 to 260 px wide and 90 to 160 px from the top
// give the outer eye corners within 2 px of each other), so a coarse grid finds it whatever
// the head's hair, neck or ears add to the box.
constexpr float kStartMinWidth = 0.4f;
constexpr float kStartMaxWidth = 1.0f;
constexpr float kStartScaleStep = 1.2f;
constexpr float kStartPositionStep = 0.1f;
// A fit counts as a face when its eyes are darker than the nose and cheeks
// (vision::eyeContrast, as the face detector's grey path asks) and one more pass of the
// cascade moves it by at most kMaxDrift of the box width (LandmarkDetector::fixedPointDrift):
// a face is nearly a fixed point of the cascade, a shaded ball is not. The best fits move 0.0036
// (built-in head), 0.0107 (mannequin) and 0.0081 (cartoon); on a skin-coloured ball 0.032 and
// a cube 0.111 (tests/render/test_landmark_features.cpp).
constexpr double kMinEyeContrast = 0.05;
constexpr float kMaxDrift = 0.02f;

}  // namespace

LandmarkFeatures frontalPicture(const render::AvatarAsset& mesh) {
    LandmarkFeatures out;
    out.view = render::frameFrontal(mesh.positions, kFrontalPictureSide, kFrontalPictureSide);
    out.picture = render::drawFrontal(mesh, out.view);
    return out;
}

Status fitLandmarks(const render::AvatarAsset& mesh, vision::LandmarkDetector& landmarks,
                    const std::string& name, LandmarkFeatures& found) {
    vision::Yuv420Image yuv;
    vision::rgbToYuv420(found.picture, yuv);
    const GrayView grey = yuv.view().y;
    // The head's box in the picture: the whole picture shows only the head, so the face is in
    // there, at a size that is a share of the head's width.
    Vec2f lo = Vec2f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const render::Vec3f& p : mesh.positions) {
        const Vec2f q = found.view.toPixel(p);
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
    }
    const float headW = hi.x() - lo.x(), centreX = 0.5f * (lo.x() + hi.x());
    vision::Shape68 shape, refit;
    float bestDrift = std::numeric_limits<float>::infinity();
    double bestContrast = 0;
    found.windows = 0;
    for (float w = kStartMinWidth * headW; w <= kStartMaxWidth * headW * 1.001f;
         w *= kStartScaleStep) {
        const float step = std::max(1.f, kStartPositionStep * w);
        for (float top = lo.y(); top + w <= hi.y() + 0.5f; top += step) {
            const vision::Box start{int(std::lround(centreX - 0.5f * w)), int(std::lround(top)),
                                    int(std::lround(w)), int(std::lround(w))};
            ++found.windows;
            if (!landmarks.fit(grey, start, shape)) continue;
            const double contrast = vision::eyeContrast(grey, shape);
            if (!(contrast >= kMinEyeContrast)) continue;
            const float drift = landmarks.fixedPointDrift(grey, shape, refit);
            if (drift < bestDrift) {
                bestDrift = drift;
                bestContrast = contrast;
                found.face = start;
                found.shape = shape;
            }
        }
    }
    found.drift = bestDrift;
    found.eyeContrast = static_cast<float>(bestContrast);
    if (!(bestDrift <= kMaxDrift)) {
        char why[96];
        if (std::isfinite(bestDrift))
            std::snprintf(why, sizeof why, "the best fit moves %.3f on a refit, more than %.3f",
                          static_cast<double>(bestDrift), static_cast<double>(kMaxDrift));
        else
            std::snprintf(why, sizeof why, "no fit with eyes darker than the skin beside them");
        return fail(name + ": no face found in the frontal picture (" + why +
                    "); give the feature points as marker nodes or with --features FILE.json");
    }
    found.points = vision::featurePoints(found.shape);
    auto hits = render::castFrontal(mesh, found.view, found.points);
    if (!hits) return fail(name + ": " + hits.error());
    found.hits = std::move(*hits);
    for (int f = 0; f < kFeatureCount; ++f)
        found.features.vertex[size_t(f)] = found.hits[size_t(f)].vertex;
    found.fitted = true;
    // Two points on one vertex: the fit put both inside an opening larger than the face it
    // learnt from (a stylised face's large eyes), and each took the rim's nearest vertex.
    for (int f = 0; f < kFeatureCount; ++f)
        for (int g = 0; g < f; ++g)
            if (found.features.vertex[size_t(f)] == found.features.vertex[size_t(g)])
                return fail(name + ": the landmark fit puts " +
                            std::string(kFeatureNames[size_t(g)]) + " and " +
                            std::string(kFeatureNames[size_t(f)]) +
                            " on one vertex; give the feature points as marker nodes or with "
                            "--features FILE.json");
    return {};
}

RgbImage drawLandmarkFit(const LandmarkFeatures& found) {
    RgbImage img = found.picture;
    if (!found.fitted) return img;
    auto plot = [&](int x, int y, uint8_t r, uint8_t g, uint8_t b) {
        if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
        uint8_t* p = img.row(y) + 3 * x;
        p[0] = r;
        p[1] = g;
        p[2] = b;
    };
    const vision::Box& f = found.face;
    for (int x = f.x; x < f.x + f.w; ++x) {
        plot(x, f.y, 255, 255, 255);
        plot(x, f.y + f.h - 1, 255, 255, 255);
    }
    for (int y = f.y; y < f.y + f.h; ++y) {
        plot(f.x, y, 255, 255, 255);
        plot(f.x + f.w - 1, y, 255, 255, 255);
    }
    for (const Eigen::Vector2f& p : found.shape)
        for (int k = -1; k <= 1; ++k) {
            const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
            plot(x + k, y, 0, 255, 0);
            plot(x, y + k, 0, 255, 0);
        }
    for (const Eigen::Vector2f& p : found.points)
        for (int k = -3; k <= 3; ++k) {
            const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
            plot(x + k, y, 255, 0, 0);
            plot(x, y + k, 255, 0, 0);
        }
    return img;
}

}  // namespace am::tool
