// The software rasteriser of the preparation's pictures (the regions' debug PNG, the frontal
// picture of the landmark way): which pixels a projected triangle covers.
#pragma once

#include <algorithm>
#include <cmath>

#include "render/mesh.h"

namespace am::render {

// Calls fn(x, y, b) for each pixel (x, y) of a width x height picture whose sample point
// (x + offset, y + offset) lies inside the triangle q (picture coordinates), b its barycentric
// coordinates. offset 0: pixel centres at integer coordinates; 0.5: at half-integers.
template <class Fn>
void rasterise(const Vec2f (&q)[3], int width, int height, float offset, Fn&& fn) {
    const float area =
        (q[1] - q[0]).x() * (q[2] - q[0]).y() - (q[1] - q[0]).y() * (q[2] - q[0]).x();
    if (!(std::abs(area) > 1e-9f)) return;
    const float xs[3] = {q[0].x(), q[1].x(), q[2].x()}, ys[3] = {q[0].y(), q[1].y(), q[2].y()};
    const int x0 = std::max(0, int(std::ceil(std::min({xs[0], xs[1], xs[2]}) - offset)));
    const int x1 = std::min(width - 1, int(std::floor(std::max({xs[0], xs[1], xs[2]}) - offset)));
    const int y0 = std::max(0, int(std::ceil(std::min({ys[0], ys[1], ys[2]}) - offset)));
    const int y1 = std::min(height - 1, int(std::floor(std::max({ys[0], ys[1], ys[2]}) - offset)));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const Vec2f p{float(x) + offset, float(y) + offset};
            float b[3];
            for (int k = 0; k < 3; ++k) {
                const Vec2f& e0 = q[(k + 1) % 3];
                const Vec2f& e1 = q[(k + 2) % 3];
                b[k] = ((e1 - e0).x() * (p - e0).y() - (e1 - e0).y() * (p - e0).x()) / area;
            }
            if (b[0] < 0 || b[1] < 0 || b[2] < 0) continue;
            fn(x, y, b);
        }
}

}  // namespace am::render
