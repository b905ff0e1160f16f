// A textured cylinder rendered on the CPU (ray cast per pixel, 2x2 supersampled) at a
// known pose in front of a textured background: exact ground truth for the head tracker's
// tests and benchmark.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/image.h"
#include "core/pose.h"

namespace am::test {

struct Scene {
    Pose pose;
    double light = 1.0;
};

// Smooth, textured "skin" on the cylinder (angle a from the face front, height y in mm).
inline double skin(double a, double y) {
    return 120 + 38 * std::sin(7 * a + 0.05 * y) + 30 * std::sin(0.11 * y + 3 * a) * std::cos(5 * a) +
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

}  // namespace am::test
