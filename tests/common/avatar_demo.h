// A scripted visitor for the avatar tests and their demo clip: a loop of kAvatarDemoLoopS
// seconds that arrives, smiles, opens the mouth, raises the brows, blinks, turns the head
// left and right, nods, and leaves (so the idle breathing and blinking show too).
#pragma once

#include "render/avatar.h"

namespace am::render {

inline constexpr double kAvatarDemoLoopS = 16.0;

// The input at time t (seconds, any value; the script repeats).
AvatarInput avatarDemoInput(double timeS);

}  // namespace am::render
