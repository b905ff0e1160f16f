// The generated parts of the built-in head around the MediaPipe face mesh (all in the head
// frame, mm): the back of the head (a shell grown from the face mesh's outer edge around to
// the back pole, so it meets the face without a gap and never crosses it), the ears, a hair
// shell cut at a hairline plane, the neck, the eyeballs and the mouth interior. Built for the
// synthetic camera's head (hal/src/synthetic/synthetic_head.h) and for
// `avatar-tool export-builtin-glb`, which writes the built-in avatar's glTF; public for the
// tests and for the synthetic camera.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "render/mesh.h"

namespace am::render {

// Material weights per vertex: albedo = skin*x + hair*y + lips*z + teeth*w + other*(1-sum),
// with "other" a per-part colour (the mouth interior's dark red), so a new AvatarLook needs
// no new buffers.
using Vec4f = Eigen::Matrix<float, 4, 1, Eigen::DontAlign>;  // unaligned: packs in vertices

struct PartVertex {
    Vec3f pos;
    Vec3f normal;
    Vec4f material;
};

struct Part {
    std::vector<PartVertex> vertices;
    std::vector<uint32_t> indices;
};

struct HeadParts {
    Part ears;
    Part hair;   // a full shell; the fragment shader cuts it at hairPlane
    Part neck;   // not turned with the head
    Part eyes;   // both eyeballs (the shader colours sclera, iris, pupil and the lid)
    Part mouth;  // the inside of the mouth, facing inward

    // The back-of-head shell: extra vertices drawn with the face (smooth normals across the
    // seam); each follows its parent outer-edge vertex's displacement times its follow
    // weight (1 at the edge, 0 at the back).
    std::vector<int> shellParent;
    std::vector<float> shellFollow;
    std::vector<Vec3f> shellRest;
    std::vector<uint32_t> shellIndices;  // into [face vertices..., shell vertices...]

    std::array<Vec3f, 2> eyeCentre;  // right (subject's), left
    Vec3f eyeRadii;
    std::array<float, 2> lidOpenY;    // lid edge (head y relative to the eye centre), open
    std::array<float, 2> lidClosedY;  // ... closed
    Vec4f hairPlane;                  // hair where n.p > w (n = xyz)
    float hairGrow = 1;               // how much the hair shell had to grow to cover the skin
    Vec3f skullCentre, skullRadii;    // the ellipsoid the shell blends into
    Vec3f pivot;                      // the head turns about this point (top of the neck)
    Vec3f lookCentre;                 // the point the view is centred on
};

// `face` is the opened face mesh (eyes and mouth cut); `features` its control vertices.
HeadParts buildHeadParts(const Mesh& face, const FeatureMap& features);

}  // namespace am::render
