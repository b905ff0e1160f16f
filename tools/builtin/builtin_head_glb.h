// The built-in head as a glTF 2.0 binary (.glb): the MediaPipe canonical face with its eyes
// and mouth opened, and the head parts render/avatar_geometry.h builds around it (back of
// the head, ears, hair cut at its hairline, neck, eyeballs, mouth interior), one primitive
// per material with the colours of the default look baked in, the 17 feature points as
// marker nodes named after them and the view's framing as nodes "look_centre" and "pivot".
// `avatar-tool prepare-avatar` turns it into the firmware's default avatar, builtin.bin.
//
// Deterministic: the same assets give the same bytes.
#pragma once

#include <string>

#include "core/result.h"

namespace am::tool {

// Reads assetsDir/canonical_face_model.obj and assetsDir/features.csv; the error is one
// line naming the file.
Result<std::string> builtinHeadGlb(const std::string& assetsDir);

}  // namespace am::tool
