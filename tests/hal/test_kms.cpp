// KMS display logic against recorded device answers (tests/hal/recorded/kms_devices.h)
// through the DrmIo seam: card, connector, CRTC and mode selection; framebuffer creation
// and modifiers; the legacy and atomic flip sequences, with and without render fences;
// hot-unplug and not-master errors; restoring the CRTC; a display whose flips never
// complete (bounded waits on a fake clock, one line, frames dropped and retried, a
// bounded stop). GBM and EGL are above the seam and need a real card (the qemu harness);
// the last tests run the real backend here.
#include <gtest/gtest.h>
#include <libdrm/drm_fourcc.h>  // am_hal has libdrm's include dir, the tests do not
#include <sys/stat.h>

#include <cerrno>
#include <csignal>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "hal/display.h"
#include "kms/kms_output.h"
#include "kms/kms_scanout.h"
#include "recorded/kms_devices.h"
#include "recorded/mirror_process.h"

namespace am::hal {
namespace {

class FakeDrm final : public DrmIo {
public:
    explicit FakeDrm(std::map<std::string, recorded::Card> cards) : cards_(std::move(cards)) {}

    int listError = 0;
    std::map<std::string, int> openErrors;
    bool master = true;
    bool atomicCap = true;
    int setCrtcError = 0;
    int flipError = 0;
    int waitError = 0;
    int commitError = 0;         // every commit
    int modesetCommitError = 0;  // commits with ALLOW_MODESET
    int connectorState = 1;      // what connectorStatus answers
    int addFbErrorWithModifiers = 0;

    // What happened.
    std::vector<int> closed;
    struct SetCrtc {
        uint32_t crtc, fb, connector;
        bool hasMode;
        KmsMode mode;
    };
    std::vector<SetCrtc> setCrtcs;
    struct AddFb {
        uint32_t flags;
        bool hasModifiers;
        uint64_t modifier0;
    };
    std::vector<AddFb> addFbs;
    std::vector<uint32_t> flips;
    int waits = 0;
    struct Commit {
        KmsAtomicRequest request;
        uint32_t flags;
    };
    std::vector<Commit> commits;
    std::vector<uint32_t> removedFbs;

    int listCards(std::vector<std::string>* paths) override {
        if (listError) return -listError;
        paths->clear();
        for (const auto& [path, card] : cards_) paths->push_back(path);
        return 0;
    }
    int open(const std::string& path) override {
        if (auto it = openErrors.find(path); it != openErrors.end()) return -it->second;
        if (!cards_.count(path)) return -ENOENT;
        const int fd = 10 + static_cast<int>(fdPaths_.size());
        fdPaths_[fd] = path;
        return fd;
    }
    void close(int fd) override { closed.push_back(fd); }
    bool isMaster(int) override { return master; }
    recorded::Card& card(int fd) { return cards_.at(fdPaths_.at(fd)); }
    int resources(int fd, KmsResources* out) override {
        if (!card(fd).kms) return -EOPNOTSUPP;
        *out = card(fd).resources;
        return 0;
    }
    int connectorStatus(int, uint32_t) override { return connectorState; }
    int getCrtc(int fd, uint32_t crtcId, KmsCrtcState* out) override {
        auto& crtcs = card(fd).crtcs;
        auto it = crtcs.find(crtcId);
        *out = it == crtcs.end() ? KmsCrtcState{} : it->second;
        return 0;
    }
    int setCrtc(int, uint32_t crtcId, uint32_t fbId, uint32_t, uint32_t, uint32_t connectorId,
                const KmsMode* mode) override {
        if (setCrtcError) return -setCrtcError;
        setCrtcs.push_back({crtcId, fbId, connectorId, mode != nullptr, mode ? *mode : KmsMode{}});
        return 0;
    }
    int addFb2(int, uint32_t, uint32_t, uint32_t, const uint32_t*, const uint32_t*, const uint32_t*,
               const uint64_t* modifiers, uint32_t flags, uint32_t* fbId) override {
        addFbs.push_back({flags, modifiers != nullptr, modifiers ? modifiers[0] : 0});
        if ((flags & DRM_MODE_FB_MODIFIERS) && addFbErrorWithModifiers)
            return -addFbErrorWithModifiers;
        *fbId = 500 + static_cast<uint32_t>(addFbs.size());
        return 0;
    }
    void rmFb(int, uint32_t fbId) override { removedFbs.push_back(fbId); }
    int pageFlip(int, uint32_t, uint32_t fbId) override {
        if (flipError) return -flipError;
        flips.push_back(fbId);
        return 0;
    }
    // A display whose flips never complete: each wait runs to its time-out on the fake
    // clock, and, like the kernel, a non-blocking commit is refused (EBUSY) while a flip
    // is in flight unless eventLost (the flip is done, only its event never comes).
    bool flipsNeverComplete = false;
    bool eventLost = false;
    int64_t clockMs = 0;
    int64_t flipMs = 1;  // how long a completing flip takes on the fake clock
    std::vector<int> waitTimeouts;
    std::vector<int64_t> busyAt;   // fake times of the commits refused as busy
    std::function<void()> onWait;  // called in every wait, before it returns

    int waitFlip(int, int timeoutMs) override {
        ++waits;
        waitTimeouts.push_back(timeoutMs);
        if (onWait) onWait();
        if (waitError) return -waitError;
        if (flipsNeverComplete) {
            clockMs += timeoutMs;
            return -ETIMEDOUT;
        }
        clockMs += std::min<int64_t>(flipMs, timeoutMs);
        pending_ = false;
        return 0;
    }
    int64_t nowMs() override { return clockMs; }
    int enableAtomic(int) override { return atomicCap ? 0 : -EOPNOTSUPP; }
    int planes(int fd, std::vector<KmsPlaneInfo>* out) override {
        *out = card(fd).planes;
        return 0;
    }
    uint32_t propertyId(int fd, uint32_t objectId, uint32_t, const char* name) override {
        const auto& props = card(fd).properties;
        auto it = props.find(objectId);
        if (it == props.end()) return 0;
        for (size_t i = 0; i < it->second.size(); ++i)
            if (it->second[i] == name) return propId(objectId, name);
        return 0;
    }
    static uint32_t propId(uint32_t objectId, const std::string& name) {
        static std::map<std::pair<uint32_t, std::string>, uint32_t> ids;
        auto [it, added] = ids.emplace(std::make_pair(objectId, name), 0);
        if (added) it->second = 1000 + static_cast<uint32_t>(ids.size());
        return it->second;
    }
    int createModeBlob(int, const KmsMode& m, uint32_t* blobId) override {
        blobMode = m;
        *blobId = 77;
        return 0;
    }
    void destroyBlob(int, uint32_t blobId) override { destroyedBlobs.push_back(blobId); }
    int atomicCommit(int, const KmsAtomicRequest& request, uint32_t flags) override {
        if (commitError) return -commitError;
        if ((flags & DRM_MODE_ATOMIC_ALLOW_MODESET) && modesetCommitError)
            return -modesetCommitError;
        if (pending_ && flipsNeverComplete && !eventLost) {
            busyAt.push_back(clockMs);
            return -EBUSY;
        }
        commits.push_back({request, flags});
        if (flags & DRM_MODE_PAGE_FLIP_EVENT) pending_ = true;
        return 0;
    }
    // Calls that block in the kernel: a legacy mode set, a commit without NONBLOCK.
    int blockingCalls() const {
        int n = static_cast<int>(setCrtcs.size());
        for (const auto& c : commits) n += (c.flags & DRM_MODE_ATOMIC_NONBLOCK) ? 0 : 1;
        return n;
    }
    KmsMode blobMode{};
    std::vector<uint32_t> destroyedBlobs;

private:
    std::map<std::string, recorded::Card> cards_;
    std::map<int, std::string> fdPaths_;
    bool pending_ = false;  // a flip event is outstanding
};

// --- card, connector, CRTC, mode ----------------------------------------------------

TEST(KmsCard, NoDriDirectory) {
    FakeDrm io({});
    io.listError = ENOENT;
    EXPECT_EQ(openCard(io, {}).error(),
              "no DRM device: /dev/dri does not exist (no KMS driver loaded; on a Raspberry Pi: "
              "dtoverlay=vc4-kms-v3d; access needs group 'video')");
}

TEST(KmsCard, ForbiddenCardNamesTheGroup) {
    FakeDrm io(recorded::raspberryPi4());
    io.openErrors = {{"/dev/dri/card0", EACCES}, {"/dev/dri/card1", EACCES}};
    EXPECT_EQ(openCard(io, {}).error(),
              "cannot open /dev/dri/card0: Permission denied (add the user to group 'video')");
}

TEST(KmsCard, SkipsTheRenderOnlyV3dCardAndDrivesVc4) {
    FakeDrm io(recorded::raspberryPi4());
    auto card = openCard(io, {});
    ASSERT_TRUE(card.ok()) << card.error();
    EXPECT_EQ(card->path, "/dev/dri/card1");
    EXPECT_EQ(io.closed, std::vector<int>{10});  // card0's fd, not leaked
    EXPECT_EQ(card->output.connectorName, "HDMI-A-1");
    EXPECT_EQ(modeName(card->output.mode), "1920x1080@60");  // preferred, not the first (4K)
    EXPECT_EQ(card->output.crtcId, 102u);                    // the CRTC the console already uses
    EXPECT_EQ(card->output.crtcIndex, 2);
}

TEST(KmsCard, ExplicitCardThatIsRenderOnly) {
    FakeDrm io(recorded::raspberryPi4());
    KmsWanted wanted;
    wanted.card = "/dev/dri/card0";
    EXPECT_EQ(openCard(io, wanted).error(),
              "/dev/dri/card0 is not a KMS display device (render-only?)");
}

TEST(KmsCard, NothingPluggedIn) {
    auto cards = recorded::raspberryPi4();
    cards["/dev/dri/card1"].resources.connectors[0].connected = false;
    FakeDrm io(cards);
    EXPECT_EQ(openCard(io, {}).error(), "no connected display on /dev/dri/card1");
}

TEST(KmsOutputSelection, ConnectorByName) {
    auto res = recorded::raspberryPi4()["/dev/dri/card1"].resources;
    KmsWanted wanted;
    wanted.connector = "HDMI-A-2";
    EXPECT_EQ(selectOutput(res, wanted, "/dev/dri/card1").error(),
              "HDMI-A-2 on /dev/dri/card1 is not connected");
    wanted.connector = "DSI-1";
    EXPECT_EQ(selectOutput(res, wanted, "/dev/dri/card1").error(),
              "/dev/dri/card1 has no connector DSI-1 (it has: HDMI-A-1 connected, HDMI-A-2)");

    res.connectors[1].connected = true;
    res.connectors[1].modes = {recorded::mode(1280, 1024, 60, true)};
    wanted.connector = "HDMI-A-2";
    auto out = selectOutput(res, wanted, "/dev/dri/card1");
    ASSERT_TRUE(out.ok()) << out.error();
    EXPECT_EQ(out->connectorId, 301u);
    EXPECT_EQ(out->crtcId, 104u);  // its encoder's only possible CRTC
}

TEST(KmsOutputSelection, FreeCrtcIsPreferredOverOneInUse) {
    KmsResources res;
    res.crtcs = {1, 2};
    res.encoders = {{10, 1, 0b11}, {11, 0, 0b11}};  // encoder 10 drives CRTC 1 already
    res.connectors = {
        {20, DRM_MODE_CONNECTOR_DSI, 1, true, 0, {11}, {recorded::mode(800, 480, 60)}}};
    auto out = selectOutput(res, {}, "card");
    ASSERT_TRUE(out.ok());
    EXPECT_EQ(out->crtcId, 2u);
    EXPECT_EQ(out->crtcIndex, 1);
    EXPECT_EQ(modeName(out->mode), "800x480@60");  // no preferred mode: the first
}

TEST(KmsOutputSelection, ModeFromTheUri) {
    const auto res = recorded::raspberryPi4()["/dev/dri/card1"].resources;
    KmsWanted wanted;
    wanted.mode = "1280x720";
    EXPECT_EQ(modeName(selectOutput(res, wanted, "c")->mode), "1280x720@60");
    wanted.mode = "1920x1080@50";
    EXPECT_EQ(modeName(selectOutput(res, wanted, "c")->mode), "1920x1080@50");
    wanted.mode = "1024x768";
    EXPECT_EQ(selectOutput(res, wanted, "/dev/dri/card1").error(),
              "HDMI-A-1 on /dev/dri/card1 has no mode 1024x768 (it has: 3840x2160@30 "
              "1920x1080@60 1920x1080@50 1280x720@60 1280x720@50 640x480@60)");
    wanted.mode = "big";
    EXPECT_EQ(selectOutput(res, wanted, "c").error(),
              "mode 'big' is not WIDTHxHEIGHT or WIDTHxHEIGHT@HZ");
}

TEST(KmsOutputSelection, RefreshIsComputedWhenTheDriverLeavesItOut) {
    KmsMode m = recorded::mode(1920, 1080, 0, true, 148500);
    m.htotal = 2200;
    m.vtotal = 1125;
    EXPECT_EQ(modeName(m), "1920x1080@60");
}

// --- framebuffers -------------------------------------------------------------------

KmsBufferInfo buffer(uint64_t modifier) {
    KmsBufferInfo b;
    b.width = 1920;
    b.height = 1080;
    b.format = DRM_FORMAT_XRGB8888;
    b.handles[0] = 3;
    b.pitches[0] = 7680;
    b.modifier = modifier;
    return b;
}

TEST(KmsFramebuffer, NoModifierFlagForAnInvalidModifier) {
    FakeDrm io(recorded::virtualGpu());
    ASSERT_TRUE(addFramebuffer(io, 10, buffer(DRM_FORMAT_MOD_INVALID)).ok());
    ASSERT_EQ(io.addFbs.size(), 1u);
    EXPECT_EQ(io.addFbs[0].flags, 0u);
    EXPECT_FALSE(io.addFbs[0].hasModifiers);
}

TEST(KmsFramebuffer, RealModifierIsPassedWithTheFlag) {
    FakeDrm io(recorded::raspberryPi4());
    const uint64_t uif = DRM_FORMAT_MOD_BROADCOM_UIF;
    ASSERT_TRUE(addFramebuffer(io, 10, buffer(uif)).ok());
    EXPECT_EQ(io.addFbs[0].flags, uint32_t{DRM_MODE_FB_MODIFIERS});
    EXPECT_EQ(io.addFbs[0].modifier0, uif);
}

TEST(KmsFramebuffer, LinearFallsBackToNoModifiersWhenRefused) {
    FakeDrm io(recorded::virtualGpu());
    io.addFbErrorWithModifiers = EINVAL;
    auto id = addFramebuffer(io, 10, buffer(DRM_FORMAT_MOD_LINEAR));
    ASSERT_TRUE(id.ok()) << id.error();
    ASSERT_EQ(io.addFbs.size(), 2u);
    EXPECT_EQ(io.addFbs[1].flags, 0u);
}

TEST(KmsFramebuffer, TiledBufferRefusedIsAnError) {
    FakeDrm io(recorded::virtualGpu());
    io.addFbErrorWithModifiers = EINVAL;
    EXPECT_EQ(addFramebuffer(io, 10, buffer(I915_FORMAT_MOD_X_TILED)).error(),
              "cannot create a framebuffer for a 1920x1080 buffer: Invalid argument");
}

// --- flips --------------------------------------------------------------------------

struct Opened {
    FakeDrm io;
    KmsCard card;
    explicit Opened(std::map<std::string, recorded::Card> cards) : io(std::move(cards)) {
        auto c = openCard(io, {});
        EXPECT_TRUE(c.ok()) << c.error();
        card = std::move(*c);
    }
};

TEST(KmsScanoutLegacy, ModeSetThenOneFlipPerFrameThenRestore) {
    Opened o(recorded::raspberryPi4());
    o.io.atomicCap = false;
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    EXPECT_FALSE(s.atomic());

    ASSERT_TRUE(s.show(501, -1).ok());
    ASSERT_EQ(o.io.setCrtcs.size(), 1u);
    EXPECT_EQ(o.io.setCrtcs[0].crtc, 102u);
    EXPECT_EQ(o.io.setCrtcs[0].fb, 501u);
    EXPECT_EQ(o.io.setCrtcs[0].connector, 300u);
    EXPECT_EQ(modeName(o.io.setCrtcs[0].mode), "1920x1080@60");
    EXPECT_TRUE(o.io.flips.empty());

    ASSERT_TRUE(s.show(502, -1).ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    EXPECT_EQ(o.io.flips, (std::vector<uint32_t>{502, 501}));
    EXPECT_EQ(o.io.waits, 2);  // each flip waited for before the next frame
    EXPECT_EQ(o.io.setCrtcs.size(), 1u);

    s.restore();
    ASSERT_EQ(o.io.setCrtcs.size(), 2u);
    EXPECT_EQ(o.io.setCrtcs[1].fb, 7u);  // the console's framebuffer is back
    EXPECT_EQ(o.io.setCrtcs[1].crtc, 102u);
}

TEST(KmsScanoutLegacy, AtomicDisabledByTheUriUsesLegacy) {
    Opened o(recorded::raspberryPi4());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, false);
    ASSERT_TRUE(s.init().ok());
    EXPECT_FALSE(s.atomic());
    ASSERT_TRUE(s.show(501, -1).ok());
    EXPECT_TRUE(o.io.commits.empty());
}

TEST(KmsScanoutAtomic, ModeSetCommitThenNonBlockingFlipsWithoutFences) {
    Opened o(recorded::virtualGpu());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.atomic());
    EXPECT_EQ(modeName(o.io.blobMode), "1024x768@60");

    ASSERT_TRUE(s.show(501, -1).ok());  // no fence: software rasteriser
    ASSERT_EQ(o.io.commits.size(), 1u);
    const auto& first = o.io.commits[0];
    // The mode set does not block in the kernel: its completion is waited for, bounded.
    EXPECT_EQ(first.flags, uint32_t{DRM_MODE_ATOMIC_ALLOW_MODESET | DRM_MODE_ATOMIC_NONBLOCK |
                                    DRM_MODE_PAGE_FLIP_EVENT});
    EXPECT_EQ(first.request.valueOf(42, FakeDrm::propId(42, "CRTC_ID")), 40u);
    EXPECT_EQ(first.request.valueOf(40, FakeDrm::propId(40, "MODE_ID")), 77u);
    EXPECT_EQ(first.request.valueOf(40, FakeDrm::propId(40, "ACTIVE")), 1u);
    EXPECT_EQ(first.request.valueOf(31, FakeDrm::propId(31, "FB_ID")), 501u);
    EXPECT_EQ(first.request.valueOf(31, FakeDrm::propId(31, "SRC_W")), uint64_t{1024} << 16);
    EXPECT_EQ(first.request.valueOf(31, FakeDrm::propId(31, "CRTC_H")), 768u);
    EXPECT_EQ(first.request.valueOf(31, FakeDrm::propId(31, "IN_FENCE_FD")), ~uint64_t{0});
    EXPECT_EQ(o.io.waits, 1);
    EXPECT_EQ(o.io.waitTimeouts[0], KmsScanout::kFlipTimeoutMs);
    EXPECT_EQ(s.onScreen(), 501u);

    ASSERT_TRUE(s.show(502, -1).ok());
    ASSERT_EQ(o.io.commits.size(), 2u);
    const auto& flip = o.io.commits[1];
    EXPECT_EQ(flip.flags, uint32_t{DRM_MODE_ATOMIC_NONBLOCK | DRM_MODE_PAGE_FLIP_EVENT});
    EXPECT_EQ(flip.request.valueOf(31, FakeDrm::propId(31, "FB_ID")), 502u);
    EXPECT_EQ(flip.request.valueOf(40, FakeDrm::propId(40, "MODE_ID")), ~uint64_t{0});
    EXPECT_EQ(o.io.waits, 2);
    EXPECT_EQ(s.onScreen(), 502u);
    EXPECT_EQ(s.inFlight(), 0u);
    EXPECT_TRUE(o.io.setCrtcs.empty());
}

TEST(KmsScanoutAtomic, RestoreIsANonBlockingCommitOfTheConsolesFramebuffer) {
    Opened o(recorded::raspberryPi4());  // the console shows framebuffer 7 at 1920x1080
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.atomic());
    ASSERT_TRUE(s.show(501, -1).ok());
    ASSERT_TRUE(s.show(502, -1).ok());
    s.restore();
    ASSERT_EQ(o.io.commits.size(), 3u);
    const auto& back = o.io.commits[2];
    EXPECT_EQ(back.flags, uint32_t{DRM_MODE_ATOMIC_ALLOW_MODESET | DRM_MODE_ATOMIC_NONBLOCK |
                                   DRM_MODE_PAGE_FLIP_EVENT});
    EXPECT_EQ(back.request.valueOf(400, FakeDrm::propId(400, "FB_ID")), 7u);
    EXPECT_EQ(back.request.valueOf(400, FakeDrm::propId(400, "SRC_W")), uint64_t{1920} << 16);
    EXPECT_EQ(back.request.valueOf(102, FakeDrm::propId(102, "ACTIVE")), 1u);
    EXPECT_EQ(modeName(o.io.blobMode), "1920x1080@60");  // the saved mode's blob
    EXPECT_EQ(o.io.waits, 3);                            // its completion waited for too
    EXPECT_EQ(o.io.blockingCalls(), 0);
}

// Vsync: every frame waits for its flip, so a renderer that redraws between camera
// frames (Display::vsync()) runs at the display's rate, not flat out.
TEST(KmsScanoutAtomic, EachFrameWaitsForItsFlipSoTheDisplayPacesTheRenderer) {
    Opened o(recorded::virtualGpu());
    o.io.flipMs = 17;  // 60 Hz
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    for (uint32_t i = 0; i < 60; ++i) ASSERT_TRUE(s.show(501 + i % 3, -1).ok());
    EXPECT_EQ(o.io.commits.size(), 60u);
    EXPECT_EQ(o.io.waits, 60);
    EXPECT_EQ(o.io.clockMs, 60 * 17);  // one refresh per frame
    auto display = openDisplay("kms:?card=/dev/dri/card0", DisplayConfig{});
    ASSERT_TRUE(display.ok()) << display.error();
    EXPECT_TRUE((*display)->vsync());
}

TEST(KmsScanoutAtomic, RenderFenceGoesInAsInFenceFd) {
    Opened o(recorded::raspberryPi4());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.atomic());
    ASSERT_TRUE(s.show(501, 33).ok());
    ASSERT_TRUE(s.show(502, 34).ok());
    EXPECT_EQ(o.io.commits[1].request.valueOf(400, FakeDrm::propId(400, "IN_FENCE_FD")), 34u);
    EXPECT_EQ(o.io.commits[1].request.valueOf(400, FakeDrm::propId(400, "CRTC_ID")), 102u);
}

TEST(KmsScanoutAtomic, RefusedModeSetFallsBackToLegacy) {
    Opened o(recorded::virtualGpu());
    o.io.modesetCommitError = EINVAL;
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    testing::internal::CaptureStderr();
    ASSERT_TRUE(s.show(501, -1).ok());
    EXPECT_EQ(testing::internal::GetCapturedStderr(),
              "avatar-mirror: warn: display kms: /dev/dri/card0 refused the atomic mode set "
              "(Invalid argument); using legacy page flips\n");
    EXPECT_FALSE(s.atomic());
    ASSERT_EQ(o.io.setCrtcs.size(), 1u);
    ASSERT_TRUE(s.show(502, -1).ok());
    EXPECT_EQ(o.io.flips, std::vector<uint32_t>{502});
}

TEST(KmsScanoutAtomic, PlaneWithoutRequiredPropertiesMeansLegacy) {
    auto cards = recorded::virtualGpu();
    cards["/dev/dri/card0"].properties[31] = {"type", "FB_ID", "CRTC_ID"};
    Opened o(cards);
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    EXPECT_FALSE(s.atomic());
}

// --- errors while running -----------------------------------------------------------

TEST(KmsScanoutErrors, UnpluggedScreenIsReportedNotCrashed) {
    Opened o(recorded::raspberryPi4());
    o.io.atomicCap = false;
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.flipError = EINVAL;
    o.io.connectorState = 0;
    EXPECT_EQ(s.show(502, -1).error(), "HDMI-A-1 was disconnected");
}

TEST(KmsScanoutErrors, DeviceGone) {
    Opened o(recorded::virtualGpu());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.commitError = ENODEV;
    EXPECT_EQ(s.show(502, -1).error(), "/dev/dri/card0 went away");
}

// --- loss and return: what the mirror's render thread does with a display that went
// away (stop, then open and start again every second, hal::Display::lost()) -----------

// The screen unplugged: the failed commit is seen as a loss, the stop puts the console's
// framebuffer back without blocking, opening the card while nothing is plugged in is one
// line, and once the screen is back a new card and scanout set the mode and flip again.
TEST(KmsLossAndReturn, UnpluggedScreenIsALossAndComesBack) {
    Opened o(recorded::raspberryPi4());  // a console to restore: framebuffer 7
    {
        KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
        ASSERT_TRUE(s.init().ok());
        ASSERT_TRUE(s.show(501, -1).ok());
        ASSERT_TRUE(s.show(502, -1).ok());
        EXPECT_FALSE(s.gone());
        o.io.commitError = EINVAL;  // a commit on an unplugged connector
        o.io.connectorState = 0;
        EXPECT_EQ(s.show(503, -1).error(), "HDMI-A-1 was disconnected");
        EXPECT_TRUE(s.gone());
        o.io.commitError = 0;
        const int64_t before = o.io.clockMs;
        s.restore();
        EXPECT_LE(o.io.clockMs - before, KmsScanout::kFlipTimeoutMs);
        EXPECT_EQ(o.io.commits.back().request.valueOf(400, FakeDrm::propId(400, "FB_ID")), 7u);
        EXPECT_EQ(o.io.blockingCalls(), 0);
    }
    o.io.card(o.card.fd).resources.connectors[0].connected = false;
    EXPECT_EQ(openCard(o.io, {}).error(), "no connected display on /dev/dri/card1");

    o.io.card(o.card.fd).resources.connectors[0].connected = true;  // plugged in again
    o.io.connectorState = 1;
    auto again = openCard(o.io, {});
    ASSERT_TRUE(again.ok()) << again.error();
    KmsScanout s(o.io, again->fd, again->path, again->output, true);
    ASSERT_TRUE(s.init().ok());
    const size_t commits = o.io.commits.size();
    ASSERT_TRUE(s.show(601, -1).ok());  // the mode set
    ASSERT_TRUE(s.show(602, -1).ok());
    EXPECT_EQ(o.io.commits.size(), commits + 2);
    EXPECT_EQ(s.onScreen(), 602u);
    EXPECT_FALSE(s.gone());
}

// The DRM device gone (a driver unbound, a USB display pulled): a loss; the stop neither
// blocks nor waits (so SIGTERM now still ends the process within 1 s), opening the card
// fails with one line naming it until it is back.
TEST(KmsLossAndReturn, DeviceGoneIsALossAndItsStopDoesNotBlock) {
    Opened o(recorded::virtualGpu());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    ASSERT_TRUE(s.show(502, -1).ok());
    o.io.commitError = ENODEV;
    o.io.waitError = ENODEV;
    o.io.connectorState = -ENODEV;
    EXPECT_EQ(s.show(503, -1).error(), "/dev/dri/card0 went away");
    EXPECT_TRUE(s.gone());
    const int64_t before = o.io.clockMs;
    testing::internal::CaptureStderr();
    s.restore();
    testing::internal::GetCapturedStderr();
    EXPECT_LT(o.io.clockMs - before, 1000);
    EXPECT_EQ(o.io.blockingCalls(), 0);

    o.io.openErrors["/dev/dri/card0"] = ENODEV;
    auto gone = openCard(o.io, {});
    ASSERT_FALSE(gone.ok());
    EXPECT_NE(gone.error().find("/dev/dri/card0"), std::string::npos) << gone.error();
    EXPECT_EQ(gone.error().find('\n'), std::string::npos) << gone.error();

    o.io.openErrors.clear();  // back
    o.io.commitError = o.io.waitError = 0;
    o.io.connectorState = 1;
    auto again = openCard(o.io, {});
    ASSERT_TRUE(again.ok()) << again.error();
    KmsScanout next(o.io, again->fd, again->path, again->output, true);
    ASSERT_TRUE(next.init().ok());
    ASSERT_TRUE(next.show(601, -1).ok());
    ASSERT_TRUE(next.show(602, -1).ok());
    EXPECT_EQ(next.onScreen(), 602u);
}

// --- a display whose flips never complete ------------------------------------------

TEST(KmsScanoutStuck, FlipThatNeverCompletesIsReportedOnceAndFramesAreDropped) {
    Opened o(recorded::virtualGpu());  // 1024x768@60: one refresh is 17 ms
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.flipsNeverComplete = true;
    testing::internal::CaptureStderr();
    int64_t longest = 0, longestAfterFirst = 0;
    for (uint32_t i = 0; i < 200; ++i) {
        const int64_t t0 = o.io.clockMs;
        ASSERT_TRUE(s.show(502 + i % 2, -1).ok());  // the tracker's frames keep coming
        longest = std::max(longest, o.io.clockMs - t0);
        if (i > 0) longestAfterFirst = std::max(longestAfterFirst, o.io.clockMs - t0);
    }
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err,
              "avatar-mirror: warn: display kms: no page flip completed on Virtual-1 of "
              "/dev/dri/card0 within 500 ms; frames are dropped until one does (retrying every "
              "1000 ms)\n");
    EXPECT_TRUE(s.stuck());
    EXPECT_EQ(s.onScreen(), 501u);
    EXPECT_EQ(s.inFlight(), 502u);  // the first frame that did not flip
    // Bounded: the first wait is the time-out, then at most one refresh per frame (plus a
    // retry), so the caller stays paced at the display's rate instead of spinning.
    EXPECT_EQ(longest, KmsScanout::kFlipTimeoutMs);
    EXPECT_EQ(longestAfterFirst, 17);
    EXPECT_EQ(o.io.clockMs, 1 + 500 + 199 * 17);  // the mode set's flip took 1 ms
    // Retried every kRetryMs: the kernel refused each commit as busy.
    ASSERT_EQ(o.io.busyAt.size(), 3u);  // near 1.5, 2.5 and 3.5 s of the 3.9 s
    for (size_t i = 1; i < o.io.busyAt.size(); ++i)
        EXPECT_GE(o.io.busyAt[i] - o.io.busyAt[i - 1], KmsScanout::kRetryMs);
    EXPECT_EQ(o.io.commits.size(), 2u);  // the mode set and the flip that got stuck
}

TEST(KmsScanoutStuck, FlipsThatCompleteAgainResumeWithOneLine) {
    Opened o(recorded::virtualGpu());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.flipsNeverComplete = true;
    testing::internal::CaptureStderr();
    for (uint32_t i = 0; i < 30; ++i) ASSERT_TRUE(s.show(502 + i % 2, -1).ok());
    o.io.flipsNeverComplete = false;
    ASSERT_TRUE(s.show(504, -1).ok());
    const std::string err = testing::internal::GetCapturedStderr();
    // 994 ms: the 500 ms time-out, 29 frames of 17 ms, the late flip's 1 ms.
    const std::string resumed =
        "avatar-mirror: warn: display kms: page flips on Virtual-1 of /dev/dri/card0 resumed after "
        "994 ms (29 frames not shown)\n";
    ASSERT_GE(err.size(), resumed.size());
    EXPECT_EQ(err.substr(err.size() - resumed.size()), resumed);
    EXPECT_FALSE(s.stuck());
    EXPECT_EQ(s.onScreen(), 504u);  // the late flip landed, then this frame flipped
    EXPECT_EQ(s.inFlight(), 0u);
}

TEST(KmsScanoutStuck, LostFlipEventIsRetriedWithANewCommit) {
    Opened o(recorded::virtualGpu());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.flipsNeverComplete = true;
    o.io.eventLost = true;  // the flips are done; their events never come
    testing::internal::CaptureStderr();
    for (uint32_t i = 0; i < 100; ++i) ASSERT_TRUE(s.show(502 + i % 2, -1).ok());
    testing::internal::GetCapturedStderr();
    // The stuck flip, then one commit per retry (each taken, each event lost again).
    EXPECT_EQ(o.io.commits.size(), 2u + 1u);
    EXPECT_EQ(s.onScreen(), 502u);  // taking the retry means the first stuck flip was done
}

TEST(KmsScanoutStuck, FirstModeSetThatNeverCompletesIsBoundedToo) {
    Opened o(recorded::virtualGpu());
    o.io.flipsNeverComplete = true;
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    testing::internal::CaptureStderr();
    ASSERT_TRUE(s.show(501, -1).ok());
    EXPECT_EQ(testing::internal::GetCapturedStderr(),
              "avatar-mirror: warn: display kms: no mode set completed on Virtual-1 of "
              "/dev/dri/card0 within 500 ms; frames are dropped until one does (retrying every "
              "1000 ms)\n");
    EXPECT_EQ(o.io.clockMs, KmsScanout::kFlipTimeoutMs);
    EXPECT_EQ(s.inFlight(), 501u);
    EXPECT_EQ(o.io.blockingCalls(), 0);
}

TEST(KmsScanoutStuck, CrtcBusyWithAnotherCommitDropsFramesWithOneLine) {
    Opened o(recorded::virtualGpu());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.commitError = EBUSY;  // another client's commit in flight
    testing::internal::CaptureStderr();
    for (uint32_t i = 0; i < 5; ++i) ASSERT_TRUE(s.show(502 + i % 2, -1).ok());
    EXPECT_TRUE(s.stuck());
    o.io.commitError = 0;
    ASSERT_TRUE(s.show(504, -1).ok());
    EXPECT_EQ(testing::internal::GetCapturedStderr(),
              "avatar-mirror: warn: display kms: /dev/dri/card0 is busy with another commit; "
              "frames on Virtual-1 are dropped until it is done\n"
              "avatar-mirror: warn: display kms: page flips on Virtual-1 of /dev/dri/card0 resumed "
              "after 1 ms (5 frames not shown)\n");
    EXPECT_EQ(s.onScreen(), 504u);
}

volatile std::sig_atomic_t gTerm = 0;

// SIGTERM while the display is stuck, arriving in the longest wait there is (a retry's):
// the render loop ends and restore() returns within 1 s of the signal on the fake clock,
// the CRTC is left alone with one line, and nothing blocks on the stuck device.
TEST(KmsScanoutStuck, SigtermWhileStuckStopsWithinOneSecond) {
    Opened o(recorded::raspberryPi4());  // a console to restore: framebuffer 7
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    ASSERT_TRUE(s.show(502, -1).ok());

    struct sigaction action {
    }, previous{};
    action.sa_handler = [](int) { gTerm = 1; };
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, &previous);
    gTerm = 0;
    o.io.flipsNeverComplete = true;
    int64_t signalMs = -1;
    o.io.onWait = [&] {
        // The wait after the first retry is the kFlipTimeoutMs one: the worst moment.
        if (signalMs < 0 && !o.io.busyAt.empty()) {
            o.io.busyAt.clear();
            o.io.eventLost = true;  // let the next retry be taken, so that its wait is long
        } else if (signalMs < 0 && o.io.eventLost &&
                   o.io.waitTimeouts.back() == KmsScanout::kFlipTimeoutMs) {
            std::raise(SIGTERM);
            signalMs = o.io.clockMs;
        }
    };
    testing::internal::CaptureStderr();
    uint32_t frame = 503;
    while (!gTerm) ASSERT_TRUE(s.show(frame++, -1).ok());
    s.restore();
    const std::string err = testing::internal::GetCapturedStderr();
    sigaction(SIGTERM, &previous, nullptr);

    ASSERT_GE(signalMs, 0);
    EXPECT_LT(o.io.clockMs - signalMs, 1000);
    EXPECT_EQ(o.io.clockMs - signalMs, KmsScanout::kFlipTimeoutMs + KmsScanout::kRestoreWaitMs);
    EXPECT_NE(err.find("avatar-mirror: warn: display kms: no page flip completed on HDMI-A-1 of "
                       "/dev/dri/card1 within 500 ms"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find("avatar-mirror: warn: display kms: not restoring the CRTC of "
                       "/dev/dri/card1: a page flip on HDMI-A-1 has not completed for "),
              std::string::npos)
        << err;
    EXPECT_EQ(o.io.blockingCalls(), 0);  // no legacy SetCrtc, no blocking commit
}

TEST(KmsScanoutStuck, RestoreWaitsBrieflyForALateFlipThenRestores) {
    Opened o(recorded::raspberryPi4());
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    o.io.flipsNeverComplete = true;
    testing::internal::CaptureStderr();
    ASSERT_TRUE(s.show(502, -1).ok());
    o.io.flipsNeverComplete = false;  // the device answers again
    s.restore();
    testing::internal::GetCapturedStderr();
    EXPECT_EQ(o.io.waitTimeouts.back(), KmsScanout::kFlipTimeoutMs);  // the restore's own
    EXPECT_EQ(o.io.commits.back().request.valueOf(400, FakeDrm::propId(400, "FB_ID")), 7u);
}

TEST(KmsScanoutErrors, NotMasterModeSet) {
    Opened o(recorded::raspberryPi4());
    o.io.atomicCap = false;
    o.io.setCrtcError = EACCES;
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, true);
    ASSERT_TRUE(s.init().ok());
    EXPECT_EQ(s.show(501, -1).error(),
              "cannot set mode 1920x1080@60 on HDMI-A-1: Permission denied (not DRM master: "
              "another process owns the display)");
}

TEST(KmsScanoutErrors, NothingToRestoreWhenNothingWasShown) {
    Opened o(recorded::virtualGpu());  // no console: GetCrtc reports no mode
    KmsScanout s(o.io, o.card.fd, o.card.path, o.card.output, false);
    ASSERT_TRUE(s.init().ok());
    ASSERT_TRUE(s.show(501, -1).ok());
    s.restore();
    EXPECT_EQ(o.io.setCrtcs.size(), 1u);  // only our mode set; removing our FB turns it off
}

// --- the real backend on this machine -----------------------------------------------

bool exists(const char* path) {
    struct stat st {};
    return stat(path, &st) == 0;
}

TEST(KmsDevice, AbsentDriFailsWithOneLine) {
    if (exists("/dev/dri")) GTEST_SKIP() << "/dev/dri exists on this machine";
    auto display = openDisplay("kms", DisplayConfig{});
    ASSERT_TRUE(display.ok()) << display.error();
    EXPECT_EQ((*display)->start().error(),
              "display kms: no DRM device: /dev/dri does not exist (no KMS driver loaded; on a "
              "Raspberry Pi: dtoverlay=vc4-kms-v3d; access needs group 'video')");
}

TEST(KmsDevice, AbsentCardFailsWithOneLine) {
    if (exists("/dev/dri/card0")) GTEST_SKIP() << "/dev/dri/card0 exists on this machine";
    auto display = openDisplay("kms:HDMI-A-1?card=/dev/dri/card0", DisplayConfig{});
    ASSERT_TRUE(display.ok()) << display.error();
    EXPECT_EQ((*display)->start().error(),
              "display kms:HDMI-A-1?card=/dev/dri/card0: cannot open /dev/dri/card0: No such file "
              "or directory (no such card; access needs group 'video')");
}

TEST(KmsDevice, ProcessExitsWithOneLineWithoutDri) {
    if (exists("/dev/dri")) GTEST_SKIP() << "/dev/dri exists on this machine";
    if (!proc::mirrorBuilt()) GTEST_SKIP() << "avatar-mirror is not built";
    const auto run = proc::runMirror("--camera " + proc::clipCamera() +
                                     " --display kms --button none --frames 1");
    EXPECT_NE(run.exitCode, 0);
    const std::string lines = proc::ownLines(run.output);
    const std::string expected =
        "avatar-mirror: error: display kms: no DRM device: /dev/dri does not exist (no KMS "
        "driver loaded; on a Raspberry Pi: dtoverlay=vc4-kms-v3d; access needs group 'video')\n";
    ASSERT_GE(lines.size(), expected.size()) << lines;
    EXPECT_EQ(lines.substr(lines.size() - expected.size()), expected);  // the last line
}

TEST(KmsDevice, UriIsChecked) {
    EXPECT_EQ(openDisplay("kms:?crtc=3", DisplayConfig{}).error(),
              "display: URI 'kms:?crtc=3': unknown parameter 'crtc' (known: card, mode, atomic)");
    EXPECT_EQ(openDisplay("kms:?atomic=maybe", DisplayConfig{}).error(),
              "display: URI 'kms:?atomic=maybe': atomic='maybe' is not a boolean (true/false)");
}

}  // namespace
}  // namespace am::hal
