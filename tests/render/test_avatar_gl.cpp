// The avatar drawn headless (hal's surfaceless EGL display, Mesa llvmpipe on the host):
// golden images of the expressions and pose, compared by PSNR, and GL state checks.
//
// Regenerate the goldens (after a deliberate change of the look), from the build folder:
//     AM_UPDATE_GOLDEN=1 ./tests/test_render --gtest_filter='AvatarGolden.*'
// which writes tests/render/golden/avatar_*.png in the source tree; review them and commit.
// Every run also writes its renders to <build>/test-scratch/avatar_golden/ for inspection.
#include <GLES3/gl3.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <span>

#include "alloc_counter.h"
#include "avatar_demo.h"
#include "ci_skip.h"
#include "core/image_io.h"
#include "hal/display.h"
#include "head_glb.h"
#include "render/avatar.h"
#include "render/avatar_prepare.h"
#include "test_data.h"

namespace am::render {
namespace {

constexpr int kW = 320, kH = 320;
// Goldens match when the PSNR over the face (faceCrop()) is at least this. llvmpipe runs
// give identical pictures here (any thread count); even Mesa's softpipe, without
// multisampling, stays above 42 dB; while a missing expression or pose drops below 30 dB
// (GoldenRendersDifferFromEachOther holds every golden to kGoldenPsnrDb - 5 against the
// neutral one).
constexpr double kGoldenPsnrDb = 36.0;

// The face part of a render (where expressions show), averaged over 2 x 2 pixel blocks so
// that a platform's anti-aliasing (or none) hardly matters while shapes still do.
RgbImage faceCrop(const RgbImage& img) {
    const int x0 = 90, y0 = 90, w = 140, h = 170, b = 2;
    RgbImage out;
    out.width = w / b;
    out.height = h / b;
    out.pixels.resize(static_cast<size_t>(out.width) * out.height * 3);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 3; ++c) {
                int sum = 0;
                for (int dy = 0; dy < b; ++dy)
                    for (int dx = 0; dx < b; ++dx)
                        sum += img.row(y0 + b * y + dy)[3 * (x0 + b * x + dx) + c];
                out.row(y)[3 * x + c] = static_cast<uint8_t>((sum + b * b / 2) / (b * b));
            }
    return out;
}

// The whole picture (head shell, hair, neck, background) is held too, since the face crop
// misses them: PSNR over every pixel at least kWholePsnrDb, and no 8 x 8 block differing by
// more than kMaxBlockDiff grey levels on average (a small wrong part, such as an ear, drowns
// in a whole-frame PSNR but not in its block). llvmpipe gives identical pictures; Mesa's
// softpipe (no multisampling) gives at least 39.2 dB and at most 9.5 per block, at edges.
// A skull 6 mm wider fails both (32.4 dB, a block of 45 at the temple; its face crop stays at
// 44.7 dB), a background 10 grey levels redder fails the PSNR (35.1 dB).
constexpr double kWholePsnrDb = 36.0;
constexpr double kMaxBlockDiff = 16.0;
constexpr int kBlock = 8;

struct BlockDiff {
    double meanAbs = 0;  // mean |difference| over the block's pixels and channels
    int x = 0, y = 0;    // its top-left corner
};

// The block of the two pictures (same size) that differs most.
BlockDiff maxBlockDiff(const RgbImage& a, const RgbImage& b) {
    BlockDiff worst;
    for (int y0 = 0; y0 + kBlock <= a.height; y0 += kBlock)
        for (int x0 = 0; x0 + kBlock <= a.width; x0 += kBlock) {
            int sum = 0;
            for (int y = y0; y < y0 + kBlock; ++y)
                for (int i = 3 * x0; i < 3 * (x0 + kBlock); ++i)
                    sum += std::abs(a.row(y)[i] - b.row(y)[i]);
            const double mean = sum / (3.0 * kBlock * kBlock);
            if (mean > worst.meanAbs) worst = {mean, x0, y0};
        }
    return worst;
}

// The built-in head, as the firmware loads it by default.
const std::string kBuiltin = std::string(AM_SOURCE_DIR) + "/assets/avatars/builtin.bin";
const std::string kGoldenDir = std::string(AM_SOURCE_DIR) + "/tests/render/golden";

class Headless {
public:
    // Empty reason: ready.
    std::string open(const std::string& name) {
        hal::DisplayConfig config;
        config.width = kW;
        config.height = kH;
        config.snapshotEvery = 4;
        config.samples = 4;
        auto d = hal::openDisplay("headless:" + test::scratchDir(name), config);
        if (!d) return d.error();
        display_ = std::move(d.value());
        if (auto s = display_->start(); !s) {
            display_.reset();
            return s.error();
        }
        // A single-sampled target to resolve into before reading back.
        glGenRenderbuffers(1, &rb_);
        glBindRenderbuffer(GL_RENDERBUFFER, rb_);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, kW, kH);
        glGenFramebuffers(1, &fbo_);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return "resolve framebuffer incomplete";
        glBindFramebuffer(GL_FRAMEBUFFER, display_->framebuffer());
        return "";
    }
    ~Headless() {
        if (display_) {
            glDeleteFramebuffers(1, &fbo_);
            glDeleteRenderbuffers(1, &rb_);
            display_->stop();
        }
    }
    hal::Display& display() { return *display_; }

    RgbImage draw(Avatar& avatar, const AvatarInput& input) {
        glBindFramebuffer(GL_FRAMEBUFFER, display_->framebuffer());
        avatar.draw(input, 0, 0, kW, kH);
        return readBack();
    }

    // The display's framebuffer, resolved, top row first.
    RgbImage readBack() {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, display_->framebuffer());
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_);
        glBlitFramebuffer(0, 0, kW, kH, 0, 0, kW, kH, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
        std::vector<uint8_t> rgba(static_cast<size_t>(kW) * kH * 4);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, kW, kH, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
        glBindFramebuffer(GL_FRAMEBUFFER, display_->framebuffer());
        RgbImage img;
        img.width = kW;
        img.height = kH;
        img.pixels.resize(static_cast<size_t>(kW) * kH * 3);
        for (int y = 0; y < kH; ++y)  // GL rows run bottom-up
            for (int x = 0; x < kW; ++x)
                for (int c = 0; c < 3; ++c)
                    img.row(kH - 1 - y)[3 * x + c] =
                        rgba[(static_cast<size_t>(y) * kW + x) * 4 + c];
        return img;
    }

private:
    std::unique_ptr<hal::Display> display_;
    GLuint fbo_ = 0, rb_ = 0;
};

#define OPEN_HEADLESS_OR_SKIP(h, name)                                                \
    do {                                                                              \
        const std::string why = (h).open(name);                                       \
        if (!why.empty()) AM_SKIP_UNLESS_CI("no headless EGL display here: " << why); \
    } while (0)

// The named test inputs: visitor dv in mm, head frame (y down), as the tracker gives them.
AvatarInput neutral() {
    AvatarInput in;
    in.visitorPresent = true;
    in.timeS = 1.0;
    return in;
}
AvatarInput expression(const std::string& name) {
    AvatarInput in = neutral();
    auto set = [&](Feature f, Vec3 v) { in.dv[static_cast<int>(f)] = v; };
    if (name == "smile") {
        set(Feature::MouthRight, {-5, -5, 1});
        set(Feature::MouthLeft, {5, -5, 1});
        set(Feature::LipBottom, {0, 1, 0});
    } else if (name == "mouth_open") {
        set(Feature::LipBottom, {0, 15, 2});
        set(Feature::LipTop, {0, -2, 0});
        set(Feature::MouthRight, {1.5, 1, 0});
        set(Feature::MouthLeft, {-1.5, 1, 0});
    } else if (name == "brows_raised") {
        for (Feature f :
             {Feature::RBrowOuter, Feature::RBrowInner, Feature::LBrowOuter, Feature::LBrowInner})
            set(f, {0, -8, 0});
        set(Feature::REyeTop, {0, -1.5, 0});
        set(Feature::LEyeTop, {0, -1.5, 0});
    } else if (name == "eyes_closed") {
        set(Feature::REyeTop, {0, 7, 0});
        set(Feature::LEyeTop, {0, 7, 0});
        set(Feature::REyeBottom, {0, -0.5, 0});
        set(Feature::LEyeBottom, {0, -0.5, 0});
    } else if (name == "head_turned_30") {
        // The visitor turns to their right (yaw > 0, METHOD.md section 0); mirrored, the
        // avatar turns toward the screen's right.
        in.head = Pose::fromEuler({30, 0, 0}, Vec3(0, 0, 600));
    }
    return in;
}
// `img` against the golden image at `golden`: the face crop's and the whole picture's PSNR and
// the worst 8x8 block (constants above); `label` names the picture, `note` ends each failure.
void expectMatchesGolden(const RgbImage& img, const std::string& golden, const std::string& label,
                         const std::string& note) {
    auto expected = loadRgb(golden);
    ASSERT_TRUE(expected.ok()) << expected.error()
                               << " (regenerate with AM_UPDATE_GOLDEN=1, see this file)";
    ASSERT_EQ(expected->width, img.width);
    ASSERT_EQ(expected->height, img.height);
    const double db = psnr(faceCrop(*expected), faceCrop(img));
    const double whole = psnr(*expected, img);
    const BlockDiff block = maxBlockDiff(*expected, img);
    std::printf(
        "golden %-24s PSNR %.1f dB, whole picture %.1f dB, worst 8x8 block %.1f at (%d, %d)\n",
        label.c_str(), db, whole, block.meanAbs, block.x, block.y);
    EXPECT_GE(db, kGoldenPsnrDb) << label << ": face differs from " << golden << note;
    EXPECT_GE(whole, kWholePsnrDb) << label << ": picture differs from " << golden << note;
    EXPECT_LE(block.meanAbs, kMaxBlockDiff) << label << ": the 8x8 block at (" << block.x << ", "
                                            << block.y << ") differs from " << golden << note;
}

const std::vector<std::string> kGoldens = {"neutral",      "smile",       "mouth_open",
                                           "brows_raised", "eyes_closed", "head_turned_30"};

// Pixels of the eye band (columns x0 .. x1) that look like sclera: bright and nearly grey (the
// skin, lids and brows are far redder or darker).
int scleraPixels(const RgbImage& img, int x0 = 90, int x1 = 230) {
    int n = 0;
    for (int y = 110; y < 160; ++y)
        for (int x = x0; x < x1; ++x) {
            const uint8_t* p = img.row(y) + 3 * x;
            const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
            n += lo > 150 && hi - lo < 50;
        }
    return n;
}

// Where each eye of `avatar` lies in a kW x kH picture with the head straight: the box from
// its outer to its inner corner and from its rest upper to its rest lower lid, projected as
// draw() projects them (pixels, top row first).
struct EyeBox {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
};
std::array<EyeBox, 2> eyeBoxes(const Avatar& avatar) {
    const AvatarMatrices m = avatar.matrices(AvatarFrame{}, static_cast<float>(kW) / kH);
    const auto pixel = [&](Feature f) {
        const Vec3f& p = avatar.faceMesh().positions[avatar.features().vertex[int(f)]];
        const Eigen::Vector4f c = m.projection * m.headModelView * p.homogeneous();
        return Eigen::Vector2f((c.x() / c.w() + 1) * 0.5f * kW, (1 - c.y() / c.w()) * 0.5f * kH);
    };
    std::array<EyeBox, 2> boxes;
    for (int e = 0; e < 2; ++e) {
        const int first = e == 0 ? int(Feature::REyeOuter) : int(Feature::LEyeOuter);
        const Eigen::Vector2f outer = pixel(Feature(first)), inner = pixel(Feature(first + 1));
        const Eigen::Vector2f top = pixel(Feature(first + 2)), bottom = pixel(Feature(first + 3));
        boxes[size_t(e)] = {static_cast<int>(std::lround(std::min(outer.x(), inner.x()))),
                            static_cast<int>(std::lround(std::max(outer.x(), inner.x()))),
                            static_cast<int>(std::lround(top.y())),
                            static_cast<int>(std::lround(bottom.y()))};
    }
    return boxes;
}

// Pixels of the eye boxes that show an eyeball rather than a lid: sclera (bright and nearly
// grey) or a blue iris (no redder than blue) anywhere in the box, and in its middle half
// (where the iris and pupil are; the mannequin's dark sockets show at the corners) a dark
// iris or pupil (no channel above 90). A lit lid is none of these: skin, redder than blue.
int eyeballPixels(const RgbImage& img, std::span<const EyeBox> boxes) {
    int n = 0;
    for (const EyeBox& b : boxes) {
        const int quarter = (b.x1 - b.x0) / 4;
        for (int y = std::max(0, b.y0); y <= std::min(kH - 1, b.y1); ++y)
            for (int x = std::max(0, b.x0); x <= std::min(kW - 1, b.x1); ++x) {
                const uint8_t* p = img.row(y) + 3 * x;
                const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
                const bool middle = x >= b.x0 + quarter && x <= b.x1 - quarter;
                n += (lo > 150 && hi - lo < 50) || p[2] >= p[0] || (middle && hi <= 90);
            }
    }
    return n;
}

// Besides the goldens: closed, the eyes show no sclera (the lid painted over the eyeball
// covers what the mesh's lids leave open at the corners), and one eye closed leaves the
// other open.
TEST(AvatarGolden, MatchesGoldenImages) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_golden");
    auto avatar = Avatar::loadPrepared(kBuiltin, AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    ASSERT_TRUE((*avatar)->initGl().ok());
    const bool update =
        std::getenv("AM_UPDATE_GOLDEN") && std::string(std::getenv("AM_UPDATE_GOLDEN")) == "1";
    const std::string outDir = std::string(AM_BINARY_DIR) + "/test-scratch/avatar_golden";
    for (const std::string& name : kGoldens) {
        const RgbImage img = h.draw(**avatar, expression(name));
        ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR)) << name;
        ASSERT_TRUE(savePng(outDir + "/avatar_" + name + ".png", img).ok());
        const int eyeball = eyeballPixels(img, eyeBoxes(**avatar));
        std::printf("%-24s eyeball pixels %d\n", name.c_str(), eyeball);
        if (name == "neutral") {
            EXPECT_GT(scleraPixels(img), 100);
            EXPECT_GT(eyeball, 100);
        } else if (name == "eyes_closed") {
            EXPECT_EQ(scleraPixels(img), 0);
            EXPECT_EQ(eyeball, 0);
        }
        const std::string golden = kGoldenDir + "/avatar_" + name + ".png";
        if (update) {
            ASSERT_TRUE(savePng(golden, img).ok()) << golden;
            continue;
        }
        expectMatchesGolden(img, golden, name, ", see " + outDir);
    }
    AvatarInput wink = expression("eyes_closed");
    wink.dv[static_cast<int>(Feature::LEyeTop)].setZero();
    wink.dv[static_cast<int>(Feature::LEyeBottom)].setZero();
    const RgbImage img = h.draw(**avatar, wink);
    const int screenLeft = scleraPixels(img, 90, 160), screenRight = scleraPixels(img, 160, 230);
    EXPECT_EQ(std::min(screenLeft, screenRight), 0);
    EXPECT_GT(std::max(screenLeft, screenRight), 50);
}

TEST(AvatarGolden, GoldenRendersDifferFromEachOther) {
    // The tolerance would not hide a broken expression: every golden differs from the
    // neutral one by much more than it.
    auto neutralImg = loadRgb(kGoldenDir + "/avatar_neutral.png");
    if (!neutralImg) AM_SKIP_UNLESS_CI("no goldens yet: " << neutralImg.error());
    for (const std::string& name : kGoldens) {
        if (name == "neutral") continue;
        auto img = loadRgb(kGoldenDir + "/avatar_" + name + ".png");
        ASSERT_TRUE(img.ok()) << img.error();
        const double db = psnr(faceCrop(*neutralImg), faceCrop(*img));
        std::printf("golden %-16s vs neutral PSNR %.1f dB\n", name.c_str(), db);
        EXPECT_LT(db, kGoldenPsnrDb - 5) << name;
    }
}

// The shipped avatars (assets/avatars/*.bin, as the firmware loads them): golden images of
// the expressions with the built-in head's whole-image checks; each picture shows a head with
// background around it, and each expression changes some part of the picture by more than
// the tolerance. Goldens: tests/render/golden/<avatar>_<expression>.png (AM_UPDATE_GOLDEN=1
// regenerates them with the built-in head's).
double coverage(const RgbImage& img, const Rgb& bg);

TEST(AvatarGolden, ShippedAvatarsMatchGoldenImages) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_shipped");
    const bool update =
        std::getenv("AM_UPDATE_GOLDEN") && std::string(std::getenv("AM_UPDATE_GOLDEN")) == "1";
    const std::string outDir = std::string(AM_BINARY_DIR) + "/test-scratch/avatar_shipped";
    for (const char* avatarName : {"mannequin", "cartoon"}) {
        const std::string path =
            std::string(AM_SOURCE_DIR) + "/assets/avatars/" + avatarName + ".bin";
        auto avatar = Avatar::loadPrepared(path, AvatarLook{}, RetargetParams{});
        ASSERT_TRUE(avatar.ok()) << avatar.error();
        ASSERT_TRUE((*avatar)->initGl().ok());
        RgbImage neutralImg;
        for (const char* expressionName :
             {"neutral", "smile", "mouth_open", "brows_raised", "eyes_closed"}) {
            const std::string name = expressionName;
            const std::string stem = std::string(avatarName) + "_" + name;
            const RgbImage img = h.draw(**avatar, expression(name));
            ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR)) << stem;
            ASSERT_TRUE(savePng(outDir + "/" + stem + ".png", img).ok());
            const double c = coverage(img, AvatarLook{}.background);
            EXPECT_GT(c, 0.25) << stem;  // a head fills a good part of the picture...
            EXPECT_LT(c, 0.85) << stem;  // ...with background around it
            const int eyeball = eyeballPixels(img, eyeBoxes(**avatar));
            std::printf("%-24s eyeball pixels %d\n", stem.c_str(), eyeball);
            if (name == "eyes_closed") {
                EXPECT_EQ(eyeball, 0) << stem;
            }
            if (name == "neutral") {
                EXPECT_GT(eyeball, 100) << stem;
                neutralImg = img;
            } else {
                // Somewhere the expression changes the picture by more than the golden
                // comparison tolerates, so a lost expression fails it (a small mouth changes
                // few pixels: not the whole-face PSNR).
                const BlockDiff change = maxBlockDiff(neutralImg, img);
                std::printf("%-24s vs neutral: face PSNR %.1f dB, worst 8x8 block %.1f\n",
                            stem.c_str(), psnr(faceCrop(neutralImg), faceCrop(img)),
                            change.meanAbs);
                EXPECT_GT(change.meanAbs, kMaxBlockDiff) << stem;
            }
            const std::string golden = kGoldenDir + "/" + stem + ".png";
            if (update) {
                ASSERT_TRUE(savePng(golden, img).ok()) << golden;
                continue;
            }
            expectMatchesGolden(img, golden, stem, "");
        }
        // A wink: the right eye (its box first) shut, the left open.
        AvatarInput wink = expression("eyes_closed");
        wink.dv[static_cast<int>(Feature::LEyeTop)].setZero();
        wink.dv[static_cast<int>(Feature::LEyeBottom)].setZero();
        const RgbImage img = h.draw(**avatar, wink);
        const std::array<EyeBox, 2> boxes = eyeBoxes(**avatar);
        EXPECT_EQ(eyeballPixels(img, std::span(boxes).first(1)), 0) << avatarName;
        EXPECT_GT(eyeballPixels(img, std::span(boxes).last(1)), 50) << avatarName;
    }
}

// Mean colour distance to the background over the picture: how much avatar there is.
double coverage(const RgbImage& img, const Rgb& bg) {
    long covered = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const uint8_t* p = img.row(y) + 3 * x;
            const double d = std::abs(p[0] - bg.r * 255) + std::abs(p[1] - bg.g * 255) +
                             std::abs(p[2] - bg.b * 255);
            covered += d > 12;
        }
    return static_cast<double>(covered) / (img.width * img.height);
}

TEST(AvatarGl, DrawsAHeadAndLeavesNoGlError) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_gl");
    auto avatar = Avatar::loadPrepared(kBuiltin, AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    ASSERT_TRUE((*avatar)->initGl().ok());
    const RgbImage img = h.draw(**avatar, neutral());
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    const double c = coverage(img, AvatarLook{}.background);
    EXPECT_GT(c, 0.25);  // a head fills a good part of the picture...
    EXPECT_LT(c, 0.85);  // ...with background around it
    // Lit, not flat: the face's brightness varies.
    int minL = 255, maxL = 0;
    for (int y = kH / 3; y < 2 * kH / 3; ++y) {
        const uint8_t* p = img.row(y) + 3 * (kW / 2);
        const int l = (p[0] + p[1] + p[2]) / 3;
        minL = std::min(minL, l);
        maxL = std::max(maxL, l);
    }
    EXPECT_GT(maxL - minL, 30);
    EXPECT_TRUE(h.display().present().ok());

    // The look is live: a green skin makes the cheek green, a red background the corner red.
    AvatarLook green;
    green.skin = {0.2f, 0.8f, 0.2f};
    green.background = {0.8f, 0.1f, 0.1f};
    (*avatar)->setLook(green);
    const RgbImage recoloured = h.draw(**avatar, neutral());
    const uint8_t* cheek = recoloured.row(kH / 2) + 3 * (kW / 2 - 40);
    EXPECT_GT(cheek[1], cheek[0] + 40);
    EXPECT_GT(cheek[1], cheek[2] + 40);
    const uint8_t* corner = recoloured.row(2) + 3 * 2;
    EXPECT_NEAR(corner[0], 204, 2);
    EXPECT_NEAR(corner[1], 26, 2);
}

// A prepared avatar (the generated test head of tests/common/head_glb.h) is drawn: lit,
// textured, with the background around it, and its mouth opens with lip_bottom's dv.
TEST(AvatarGl, DrawsAPreparedAvatar) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_prepared");
    const std::string glb = test::headGlb().glb();
    auto model = loadGltfFromMemory(
        std::span(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()), "head.glb");
    ASSERT_TRUE(model.ok()) << model.error();
    auto features = featuresFromNodes(*model, "head.glb");
    ASSERT_TRUE(features.ok()) << features.error();
    auto asset = prepareAvatar(*model, *features);
    ASSERT_TRUE(asset.ok()) << asset.error();
    const std::string path = test::scratchDir("avatar_prepared_file") + "/head.bin";
    ASSERT_TRUE(writeAvatarAsset(path, *asset).ok());
    auto avatar = Avatar::loadPrepared(path, AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    ASSERT_TRUE((*avatar)->initGl().ok());
    AvatarInput in = neutral();
    const RgbImage rest = h.draw(**avatar, in);
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    const std::string out = std::string(AM_BINARY_DIR) + "/test-scratch/avatar_prepared_file";
    (void)savePng(out + "/prepared_rest.png", rest);
    const double c = coverage(rest, AvatarLook{}.background);
    EXPECT_GT(c, 0.2);
    EXPECT_LT(c, 0.9);
    in.dv[static_cast<int>(Feature::LipBottom)] = Vec3(0, 10, 0);
    // The frame's own work (deformation, normals, upload, draws) allocates nothing.
    glBindFramebuffer(GL_FRAMEBUFFER, h.display().framebuffer());
    const long before = test::allocations();
    (*avatar)->draw(in, 0, 0, kW, kH);
    EXPECT_EQ(test::allocations() - before, 0);
    const RgbImage open = h.draw(**avatar, in);
    (void)savePng(out + "/prepared_mouth_open.png", open);
    EXPECT_LT(psnr(rest, open), 40.0);
    EXPECT_TRUE(h.display().present().ok());
}

TEST(AvatarGl, DrawsOnlyIntoItsViewport) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_viewport");
    auto avatar = Avatar::loadPrepared(kBuiltin, AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    ASSERT_TRUE((*avatar)->initGl().ok());
    glBindFramebuffer(GL_FRAMEBUFFER, h.display().framebuffer());
    glViewport(0, 0, kW, kH);
    glClearColor(0.f, 1.f, 0.f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT);
    // The left half only.
    (*avatar)->draw(neutral(), 0, 0, kW / 2, kH);
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    GLboolean scissor = GL_TRUE, depth = GL_TRUE;
    glGetBooleanv(GL_SCISSOR_TEST, &scissor);
    glGetBooleanv(GL_DEPTH_TEST, &depth);
    EXPECT_FALSE(scissor);
    EXPECT_FALSE(depth);
    const RgbImage img = h.readBack();
    const uint8_t* right = img.row(kH / 2) + 3 * (3 * kW / 4);
    EXPECT_EQ(right[0], 0);
    EXPECT_EQ(right[1], 255);
    const uint8_t* corner = img.row(2) + 3 * 2;  // the avatar's own background, left half
    EXPECT_NEAR(corner[2], AvatarLook{}.background.b * 255, 2);
}

TEST(AvatarGl, IdleAvatarBreathesAndBlinks) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_idle");
    AvatarOptions options;
    options.motion.blinkIntervalS = 4;
    auto avatar = Avatar::loadPrepared(kBuiltin, AvatarLook{}, RetargetParams{}, options);
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    ASSERT_TRUE((*avatar)->initGl().ok());
    AvatarInput idle;
    idle.visitorPresent = false;
    std::vector<RgbImage> frames;
    for (double t : {0.0, 1.0, 2.0}) {
        idle.timeS = t;
        frames.push_back(h.draw(**avatar, idle));
    }
    EXPECT_LT(psnr(frames[0], frames[1]), 45.0);  // not frozen
    EXPECT_LT(psnr(frames[1], frames[2]), 45.0);
}

// Largest difference of any pixel's channel between two pictures of the same size.
int maxPixelDiff(const RgbImage& a, const RgbImage& b) {
    int worst = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i)
        worst = std::max(worst, std::abs(a.pixels[i] - b.pixels[i]));
    return worst;
}

// DeformOn::VertexShader draws what DeformOn::Cpu draws: per shipped avatar and expression
// the two pictures' face crops agree to at least kShaderAgreeDb (measured: 40.8 to 47.3 dB;
// the shader keeps the file's normals, avatar.h DeformOn, so the two differ in shading where
// the mesh bends), and each expression's CPU picture differs from the neutral one by
// kShaderMinMoveDb more than that (measured: 17.8 to 29.9 dB), so a shader that ignores dv,
// and so draws the neutral face, fails. The cartoon's smile is left out: its small mouth
// moves too few pixels (38.6 dB against neutral) to tell.
constexpr double kShaderAgreeDb = 39.0;
constexpr double kShaderMinMoveDb = 3.0;

TEST(AvatarGl, VertexShaderDeformationMatchesTheCpu) {
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_shader_deform");
    const std::string out = std::string(AM_BINARY_DIR) + "/test-scratch/avatar_shader_deform";
    for (const char* name : {"builtin", "cartoon"}) {
        const std::string path = std::string(AM_SOURCE_DIR) + "/assets/avatars/" + name + ".bin";
        AvatarOptions shaderOptions;
        shaderOptions.deformOn = DeformOn::VertexShader;
        auto cpu = Avatar::loadPrepared(path, AvatarLook{}, RetargetParams{});
        auto shader = Avatar::loadPrepared(path, AvatarLook{}, RetargetParams{}, shaderOptions);
        ASSERT_TRUE(cpu.ok()) << cpu.error();
        ASSERT_TRUE(shader.ok()) << shader.error();
        ASSERT_TRUE((*cpu)->initGl().ok());
        const Status s = (*shader)->initGl();
        ASSERT_TRUE(s.ok()) << s.error();
        const RgbImage neutralCpu = h.draw(**cpu, neutral());
        const RgbImage neutralShader = h.draw(**shader, neutral());
        EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
        EXPECT_GE(psnr(faceCrop(neutralCpu), faceCrop(neutralShader)), kShaderAgreeDb) << name;
        for (const char* e : {"smile", "mouth_open", "brows_raised", "eyes_closed"}) {
            if (std::string(name) == "cartoon" && std::string(e) == "smile") continue;
            const AvatarInput in = expression(e);
            const RgbImage a = h.draw(**cpu, in);
            glBindFramebuffer(GL_FRAMEBUFFER, h.display().framebuffer());
            const long before = test::allocations();
            (*shader)->draw(in, 0, 0, kW, kH);
            EXPECT_EQ(test::allocations() - before, 0) << name << " " << e;
            const RgbImage b = h.readBack();
            const std::string label = std::string(name) + "_" + e;
            (void)savePng(out + "/" + label + "_cpu.png", a);
            (void)savePng(out + "/" + label + "_shader.png", b);
            const double agree = psnr(faceCrop(a), faceCrop(b));
            const double moved = psnr(faceCrop(a), faceCrop(neutralCpu));
            std::printf(
                "%-24s shader against CPU: face %.1f dB, whole %.1f dB, max pixel difference "
                "%d; CPU against neutral: face %.1f dB\n",
                label.c_str(), agree, psnr(a, b), maxPixelDiff(a, b), moved);
            EXPECT_GE(agree, kShaderAgreeDb) << label;
            EXPECT_LT(moved, kShaderAgreeDb - kShaderMinMoveDb) << label << ": too small to tell";
        }
    }
}

TEST(AvatarDemo, RendersTheScriptHeadless) {
    // The demo clip: test-scratch/avatar_demo/out.y4m (and a PNG every 4th frame), 2 fps of
    // the scripted loop.
    Headless h;
    OPEN_HEADLESS_OR_SKIP(h, "avatar_demo");
    auto avatar = Avatar::loadPrepared(kBuiltin, AvatarLook{}, RetargetParams{});
    ASSERT_TRUE(avatar.ok()) << avatar.error();
    ASSERT_TRUE((*avatar)->initGl().ok());
    RgbImage previous;
    int changed = 0, frames = 0;
    for (double t = 0; t < kAvatarDemoLoopS; t += 0.5, ++frames) {
        const RgbImage img = h.draw(**avatar, avatarDemoInput(t));
        ASSERT_TRUE(h.display().present().ok());
        if (!previous.pixels.empty()) changed += psnr(previous, img) < 50.0;
        previous = img;
    }
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    EXPECT_GE(changed, frames * 3 / 4);  // it moves (a still visitor gives still frames)
}

}  // namespace
}  // namespace am::render
