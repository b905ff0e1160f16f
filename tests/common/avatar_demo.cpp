#include "avatar_demo.h"

#include <algorithm>
#include <cmath>

namespace am::render {

namespace {

// 0 outside [a, d], 1 in [b, c], smooth ramps between.
double window(double t, double a, double b, double c, double d) {
    auto ramp = [](double x) {
        x = std::clamp(x, 0.0, 1.0);
        return x * x * (3 - 2 * x);
    };
    if (t <= a || t >= d) return 0;
    if (t < b) return ramp((t - a) / (b - a));
    if (t <= c) return 1;
    return 1 - ramp((t - c) / (d - c));
}

}  // namespace

AvatarInput avatarDemoInput(double timeS) {
    const double t =
        std::fmod(std::fmod(timeS, kAvatarDemoLoopS) + kAvatarDemoLoopS, kAvatarDemoLoopS);
    AvatarInput in;
    in.timeS = timeS;
    in.visitorPresent = t >= 1.0 && t < 13.0;  // idle for 1 s and for the last 3 s
    auto set = [&](Feature f, const Vec3& v) { in.dv[static_cast<int>(f)] += v; };

    const double smile = window(t, 1.5, 2.0, 3.0, 3.5);
    set(Feature::MouthRight, smile * Vec3(-5, -5, 1));
    set(Feature::MouthLeft, smile * Vec3(5, -5, 1));

    const double open = window(t, 3.5, 4.0, 4.8, 5.3);
    set(Feature::LipBottom, open * Vec3(0, 15, 2));
    set(Feature::LipTop, open * Vec3(0, -2, 0));

    const double brows = window(t, 5.3, 5.7, 6.5, 7.0);
    for (Feature f :
         {Feature::RBrowOuter, Feature::RBrowInner, Feature::LBrowOuter, Feature::LBrowInner})
        set(f, brows * Vec3(0, -8, 0));

    const double blink = window(t, 7.2, 7.3, 7.4, 7.55) + window(t, 12.2, 12.3, 12.4, 12.55);
    set(Feature::REyeTop, blink * Vec3(0, 7, 0));
    set(Feature::LEyeTop, blink * Vec3(0, 7, 0));

    // Head: turn to the visitor's right, then left, then a nod (METHOD.md angles).
    const double yaw = 30 * (window(t, 7.8, 8.6, 9.0, 9.8) - window(t, 9.8, 10.6, 11.0, 11.8));
    const double pitch = 12 * std::sin(std::clamp(t - 11.8, 0.0, 1.2) / 1.2 * 2 * 3.14159265358979);
    in.head = Pose::fromEuler({yaw, pitch, 0.2 * yaw}, Vec3(0, 0, 600));
    return in;
}

float eyeOpenness(const Avatar& avatar, std::span<const Vec3f> deformed, int eye) {
    const Feature top = eye == 0 ? Feature::REyeTop : Feature::LEyeTop;
    const Feature bottom = eye == 0 ? Feature::REyeBottom : Feature::LEyeBottom;
    const Vec3f& t = deformed[size_t(avatar.features().vertex[static_cast<int>(top)])];
    const Vec3f& b = deformed[size_t(avatar.features().vertex[static_cast<int>(bottom)])];
    const float rest = std::max(0.1f, avatar.preparedAsset().eyeOpeningMm[size_t(eye)]);
    return std::clamp((b.y() - t.y()) / rest, 0.f, 1.5f);
}

}  // namespace am::render
