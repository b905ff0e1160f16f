// A scripted visitor for the avatar tests and their demo clip: a loop of kAvatarDemoLoopS
// seconds that arrives, smiles, opens the mouth, raises the brows, blinks, turns the head
// left and right, nods, and leaves (so the idle breathing and blinking show too).
#pragma once

#include "render/avatar.h"

namespace am::render {

inline constexpr double kAvatarDemoLoopS = 16.0;

// The input at time t (seconds, any value; the script repeats).
AvatarInput avatarDemoInput(double timeS);

// 0 (closed) .. 1 (rest opening) for the right (0) and left (1) eye of `avatar`'s deformed
// vertices: the lid feature points' distance over the prepared file's rest opening.
float eyeOpenness(const Avatar& avatar, std::span<const Vec3f> deformed, int eye);

}  // namespace am::render
