// A textured cylinder rendered on the CPU (ray cast per pixel, 2x2 supersampled) at a
// known pose in front of a textured background: exact ground truth for the head tracker's
// tests and benchmark.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "core/features.h"
#include "core/image.h"
#include "core/pose.h"
#include "pyramid.h"
#include "vision/track_result.h"

namespace am::test {

struct Scene {
    Pose pose;
    double light = 1.0;
};

// Smooth, textured "skin" on the cylinder (angle a from the face front, height y in mm).
inline double skin(double a, double y) {
    return 120 + 38 * std::sin(7 * a + 0.05 * y) +
           30 * std::sin(0.11 * y + 3 * a) * std::cos(5 * a) +
           18 * std::sin(23 * a) * std::sin(0.3 * y + 1.0) + 10 * std::cos(0.23 * y - 11 * a);
}
inline double background(double u, double v) {
    return 90 + 40 * std::sin(0.031 * u) * std::cos(0.027 * v) + 25 * std::sin(0.09 * u + 0.05 * v);
}

inline double shade(const Scene& s, int w, int h, double f, double r, double u, double v) {
    const double cx = (w - 1) * 0.5, cy = (h - 1) * 0.5;
    const Mat3 Rt = s.pose.R.transpose();
    const Vec3 o = -(Rt * s.pose.T);
    const Vec3 d = Rt * Vec3((u - cx) / f, (v - cy) / f, 1);
    const double a = d.x() * d.x() + d.z() * d.z();
    const double b = 2 * (o.x() * d.x() + o.z() * d.z());
    const double c = o.x() * o.x() + o.z() * o.z() - r * r;
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
        const Vec3 X = o + (-b - std::sqrt(disc)) / (2 * a) * d;
        if (std::abs(X.y()) < 110) return s.light * skin(std::atan2(X.x(), -X.z()), X.y());
    }
    return background(u, v);
}

inline GrayImage renderCylinder(const Scene& s, int w, int h, double f, double r) {
    GrayImage image(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double sum = 0;
            for (double dy : {-0.25, 0.25})
                for (double dx : {-0.25, 0.25}) sum += shade(s, w, h, f, r, x + dx, y + dy);
            image(x, y) = static_cast<uint8_t>(std::clamp(sum / 4 + 0.5, 0.0, 255.0));
        }
    return image;
}

// The 17 feature points of an average face (MediaPipe canonical mesh), in outer-eye
// distances from the eye centres, x right, y down (core/features.h order).
// clang-format off
inline constexpr double kAverageFaceLayout[kFeatureCount][2] = {
    {-0.500, -0.003}, {-0.209, 0.006}, {-0.360, -0.034}, {-0.360, 0.034},  //
    {0.500, -0.003},  {0.209, 0.006},  {0.360, -0.034},  {0.360, 0.034},   //
    {-0.717, -0.241}, {-0.157, -0.267}, {0.717, -0.241}, {0.157, -0.267},  //
    {-0.276, 0.785},  {0.276, 0.785},  {0.000, 0.680},   {0.000, 0.900},   //
    {0.000, 0.349},
};
// clang-format on

// Two frames of the cylinder 600 mm from a 640x480 camera with f = 500 px, the second 3 deg
// and a few mm away from the first (benchmarks alternate between them so that every call
// tracks a real motion), with their pyramids (gradients on), the face box a detector would
// give (117 px wide) and the feature points of an average face in it.
struct CylinderPair {
    static constexpr int kW = 640, kH = 480;
    static constexpr double kF = 500;
    GrayImage a, b;
    vision::Pyramid pa, pb;

    explicit CylinderPair(int maxLevel = 3) {
        const Vec3 T(0, 0, 600);
        a = renderCylinder({Pose::fromEuler({0, 0, 0}, T)}, kW, kH, kF, 80);
        b = renderCylinder({Pose::fromEuler({3, -2, 1}, T + Vec3(3, -2, 5))}, kW, kH, kF, 80);
        vision::PyramidParams p;
        p.gradients = true;
        p.maxLevel = maxLevel;
        (void)pa.build(a.view(), p);
        (void)pb.build(b.view(), p);
    }
    static vision::Box box() {
        const int w = static_cast<int>(kF * 0.875 * 160 / 600);
        return {kW / 2 - w / 2, kH / 2 - w * 11 / 20, w, w * 11 / 10};
    }
    static std::array<Eigen::Vector2f, kFeatureCount> featurePoints() {
        const vision::Box fb = box();
        const double eye = fb.w / 1.55, cx = fb.x + fb.w / 2.0, cy = fb.y + fb.h * 0.35;
        std::array<Eigen::Vector2f, kFeatureCount> p;
        for (int i = 0; i < kFeatureCount; ++i)
            p[static_cast<size_t>(i)] =
                Eigen::Vector2f(static_cast<float>(cx + kAverageFaceLayout[i][0] * eye),
                                static_cast<float>(cy + kAverageFaceLayout[i][1] * eye));
        return p;
    }
};

}  // namespace am::test
