// The avatar: a prepared head (avatar_asset.h, made by `avatar-tool prepare-avatar` from a
// glTF model; the default one is the built-in head, avatars/builtin.bin), deformed by the
// visitor's feature displacements through its RBF weights (rbf.h) and drawn with GLES 3 into
// the current context.
//
// Threads and context: loadPrepared(), deform() and deformVertices() need no GL; initGl(),
// draw() and releaseGl() must run on the thread whose EGL context is current (the
// display's), the same context every time.
//
// MIRROR CONVENTION (RetargetParams::mirror, default true): the avatar is drawn as the
// visitor's mirror image, exactly as the mirrored camera inset shows the visitor. The face is
// deformed and posed in the visitor's own head frame (the visitor's right brow moves the
// avatar's right brow), then the whole picture is reflected left-right. So what the visitor
// sees behaves like a mirror: raising their right brow raises the brow on the SCREEN's
// right (their right side, as in a mirror), turning their head to their right (yaw > 0)
// turns the avatar toward the screen's right, tilting their head toward their right
// shoulder tilts the avatar toward the screen's right. With mirror = false the avatar is
// drawn as the camera sees the visitor (unmirrored).
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/features.h"
#include "core/pose.h"
#include "core/result.h"
#include "render/avatar_asset.h"
#include "render/kmeans.h"
#include "render/mesh.h"
#include "render/rbf.h"
#include "render/retarget.h"

namespace am::render {

struct Rgb {
    float r = 0, g = 0, b = 0;  // 0..1, sRGB
};

// Config: [avatar.look]. skin, hair, eye and lips tint the materials a model marks with them
// (avatar_asset.h AvatarLookColour: the built-in head marks its skin, neck, brows, hair, iris
// and lips); background fills the viewport behind any avatar.
struct AvatarLook {
    Rgb skin{0.86f, 0.67f, 0.55f};
    Rgb hair{0.23f, 0.14f, 0.08f};
    Rgb eye{0.25f, 0.42f, 0.55f};  // iris
    Rgb lips{0.72f, 0.38f, 0.38f};
    Rgb background{0.10f, 0.12f, 0.16f};
};

// Config: [avatar.motion].
struct AvatarMotion {
    float blinkIntervalS = 4.0f;  // idle: mean time between blinks (0: no blinking); 1 .. 10
    float breathPeriodS = 4.5f;   // idle: breathing period (0: none); 2 .. 10
    float idleSwayDeg = 4.0f;     // idle: amplitude of the slow head sway; 0 .. 10
    float presenceFadeS = 0.4f;   // cross-fade between idle and tracking; 0 .. 2
};

// Where a frame's deformation D = W * dv runs (docs/avatars.md, "Drawing on the board").
enum class DeformOn {
    // The CPU deforms the positions, computes the normals of the deformed mesh and uploads
    // both in one buffer per frame.
    Cpu,
    // The vertex shader: W in an RGBA32F texture read with texelFetch by gl_VertexID, dv as
    // a uniform array, positions, normals and UVs in static buffers. The normals are the
    // file's, not turned by the deformation: the CPU does no per-vertex work.
    VertexShader,
};

struct AvatarOptions {
    RbfParams rbf;
    DeformOn deformOn = DeformOn::Cpu;
    AvatarMotion motion;
    float regionControlWeight = 100.f;  // see avatarRegions()
};

struct AvatarInput {
    // The visitor's head pose (METHOD.md section 0). Only R is used: the avatar stays
    // centred in its viewport and turns about the top of its neck (T is ignored).
    Pose head;
    std::array<Vec3, kFeatureCount> dv = zeroDv();  // head frame, visitor mm
    bool visitorPresent = false;                    // false: idle (breathing, blinking, swaying)
    double timeS = 0;  // monotonic seconds (drives idle motion and fades)

    static std::array<Vec3, kFeatureCount> zeroDv() {
        std::array<Vec3, kFeatureCount> a;
        for (Vec3& v : a) v.setZero();
        return a;
    }
};

// What one frame shows after retargeting, idle motion and fades (animate()).
struct AvatarFrame {
    Mat3 R = Mat3::Identity();       // head rotation (camera frame of METHOD.md)
    Vec3f offsetMm = Vec3f::Zero();  // small idle bob of the whole bust
    FeatureDisplacements dv = FeatureDisplacements::Zero();  // avatar mm, head frame
};

// The transforms of one frame: head frame -> GL eye space, and the projection.
struct AvatarMatrices {
    Eigen::Matrix4f headModelView;
    Eigen::Matrix4f projection;
    bool mirrored = true;
};

class Avatar {
public:
    // Reads a prepared avatar (avatar-tool prepare-avatar, avatar_asset.h): its mesh,
    // materials, decoded textures, feature vertices, regions and weights W come from the file
    // (nothing is solved or decoded here), and draw() draws its primitives, one draw call per
    // material. The error is one line naming the file. No GL.
    static Result<std::unique_ptr<Avatar>> loadPrepared(const std::string& path,
                                                        const AvatarLook& look,
                                                        const RetargetParams& retarget,
                                                        const AvatarOptions& options = {});
    ~Avatar();
    Avatar(const Avatar&) = delete;
    Avatar& operator=(const Avatar&) = delete;

    // Compiles the shaders and makes the buffers in the current context; checks GL errors.
    Status initGl();
    // Frees the GL objects (current context). Also done by the destructor if initGl() ran,
    // which then needs the context current: destroy the Avatar before the display stops.
    void releaseGl();

    // Draws one frame into the given viewport of the currently bound framebuffer (the
    // caller binds the display's framebuffer(); its multisampling is the display's): animates
    // (idle motion, fades), retargets, deforms (AvatarOptions::deformOn: on the CPU, D = W *
    // dv, normals recomputed, the vertices uploaded; or in the vertex shader, dv set as
    // uniforms), clears the viewport (scissored) to look.background and draws with depth test
    // and per-pixel lighting, one draw call per material. Leaves glViewport at the given rectangle,
    // scissor, depth test, culling and blending disabled, no program, VAO or array buffer bound.
    // Allocates nothing. Does nothing before initGl().
    void draw(const AvatarInput& input, int viewportX, int viewportY, int w, int h);

    // CPU deformation, no GL: retargets the visitor's dv and writes the deformed face mesh
    // (faceMesh() vertex order, head frame, avatar mm) into out (faceMesh().vertexCount()).
    void deform(const std::array<Vec3, kFeatureCount>& visitorDv, std::span<Vec3f> out) const;
    // The same from avatar displacements (after retargeting).
    void deformAvatar(const FeatureDisplacements& dv, std::span<Vec3f> out) const;
    // What draw() does on the CPU per frame with DeformOn::Cpu: the deformed positions and
    // their normals (the file's normal turned by the change of the normal computed over the
    // mesh), interleaved, 6 floats per vertex (faceMesh() order) into `vertices` (6 x
    // faceMesh().vertexCount()). Allocates nothing.
    void deformVertices(const FeatureDisplacements& dv, std::span<float> vertices);
    // Pose and avatar dv of one frame (idle motion, presence fade); advances the fade state.
    AvatarFrame animate(const AvatarInput& input);

    // The transforms draw() uses for `frame` in a viewport of this aspect (w / h).
    AvatarMatrices matrices(const AvatarFrame& frame, float aspect) const;

    void setLook(const AvatarLook& look) { look_ = look; }
    void setRetarget(const RetargetParams& params);

    const Mesh& faceMesh() const { return face_; }  // the rest mesh, all draws' triangles
    const FeatureMap& features() const { return features_; }
    const RbfDeformer& deformer() const { return rbf_; }
    const KMeansResult& regions() const { return regions_; }
    const Retargeter& retargeter() const { return retargeter_; }
    // The prepared avatar's materials, textures and draws.
    const AvatarAsset& preparedAsset() const { return *prepared_; }
    // Whether draw() paints the lid over this material (an eyeball's, found at load: every
    // vertex of its draw keeps its rest position, a part not joined to the face, and lies
    // within half the eye distance of an eye's centre).
    bool isEyeball(uint32_t material) const;

    struct Gl;  // GL objects, defined in avatar.cpp

private:
    Avatar() = default;

    AvatarLook look_;
    AvatarOptions options_;
    Mesh face_;
    FeatureMap features_;
    KMeansResult regions_;
    RbfDeformer rbf_;
    Retargeter retargeter_;
    float eyeDistanceMm_ = 0, mouthWidthMm_ = 0;
    Vec3f lookCentre_ = Vec3f::Zero(), pivot_ = Vec3f::Zero();  // framing (AvatarAsset)
    std::vector<uint32_t> drawIndices_;  // all draws' triangles, in draw order
    std::array<float, 2> restEyeOpening_{};

    // Per-frame buffers (sized at load).
    std::vector<Vec3f> deformed_;
    std::vector<Vec3f> normals_;

    // Animation state.
    double lastTimeS_ = 0;
    float presence_ = 0;
    bool started_ = false;

    std::unique_ptr<Gl> gl_;

    // The prepared avatar's draw data (its positions and W live in face_ and rbf_), and the
    // normals computed over its rest mesh: a frame's normal is the file's normal turned by
    // the change of the computed one, so authored normals and seams survive deformation.
    std::unique_ptr<AvatarAsset> prepared_;
    std::vector<Vec3f> restComputedNormals_;

    // The lid painted over an eyeball as the eye closes (the mesh's lids alone leave the
    // sclera showing where they do not quite meet, at the corners): per eyeball material a
    // flag; per eye the material of its upper lid (the eye_top control vertex's draw) and
    // that material's linear texture colour at the vertex (1 untextured); the x (head frame)
    // between the eyes that tells a fragment's eye, and whether the right eye lies below it.
    std::vector<uint8_t> eyeball_;
    std::array<uint32_t, 2> lidMaterial_{};
    std::array<Vec3f, 2> lidTexel_{Vec3f::Ones(), Vec3f::Ones()};
    float eyeSplitX_ = 0;
    bool rightEyeFirst_ = true;
    void findEyeballs();
    void setLidUniforms(const Gl& g, const FeatureDisplacements& dv) const;
    Status initGl(Gl& g);
};

}  // namespace am::render
