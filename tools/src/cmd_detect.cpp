// avatar-tool detect: faces in still images, one line "file,x,y,w,h,score" per face (no
// header line; best face first within a file). Stills go through the same I420 path as
// camera frames (BT.601 limited range).
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "assets.h"
#include "command.h"
#include "core/image_io.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"

namespace am::tool {
namespace {

void drawBox(RgbImage& img, const vision::Box& b, uint8_t r, uint8_t g, uint8_t bl, int t) {
    auto put = [&](int x, int y) {
        if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
        uint8_t* p = img.row(y) + 3 * x;
        p[0] = r;
        p[1] = g;
        p[2] = bl;
    };
    for (int k = 0; k < t; ++k) {
        for (int x = b.x; x < b.x + b.w; ++x) {
            put(x, b.y + k);
            put(x, b.y + b.h - 1 - k);
        }
        for (int y = b.y; y < b.y + b.h; ++y) {
            put(b.x + k, y);
            put(b.x + b.w - 1 - k, y);
        }
    }
}

int runDetect(std::span<char*> args) {
    std::string assets, skinPath, eigenPath, landmarksPath, debugDir;
    vision::DetectorParams params;
    std::vector<std::string> images;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        auto next = [&]() -> const char* { return i + 1 < args.size() ? args[++i] : nullptr; };
        if (a == "--assets" || a == "--skin" || a == "--eigen" || a == "--landmarks" ||
            a == "--set" || a == "--debug") {
            const char* v = next();
            if (!v) {
                std::fprintf(stderr, "avatar-tool detect: %s needs a value\n", a.c_str());
                return 2;
            }
            if (a == "--assets")
                assets = v;
            else if (a == "--skin")
                skinPath = v;
            else if (a == "--eigen")
                eigenPath = v;
            else if (a == "--landmarks")
                landmarksPath = v;
            else if (a == "--debug")
                debugDir = v;
            else {
                const std::string kv = v;
                const size_t eq = kv.find('=');
                const Status st =
                    eq == std::string::npos
                        ? Status(fail("--set " + kv + ": expected KEY=VALUE"))
                        : vision::setDetectorParam(params, kv.substr(0, eq), kv.substr(eq + 1));
                if (!st) {
                    std::fprintf(stderr, "avatar-tool detect: %s\n", st.error().c_str());
                    return 2;
                }
            }
        } else if (a.starts_with("--")) {
            std::fprintf(stderr, "avatar-tool detect: unknown option %s\n", a.c_str());
            return 2;
        } else {
            images.push_back(a);
        }
    }
    if (images.empty()) {
        std::fprintf(stderr,
                     "usage: avatar-tool detect [--assets DIR] [--skin FILE] [--eigen FILE] "
                     "[--landmarks FILE] "
                     "[--set KEY=VALUE]... [--debug DIR] IMAGE...\n");
        return 2;
    }
    if (skinPath.empty()) skinPath = findAsset(assets, "skin_ht.bin");
    if (eigenPath.empty()) eigenPath = findAsset(assets, "eigenfaces.bin");
    auto detector = vision::FaceDetector::load(skinPath, eigenPath, params);
    if (!detector) {
        std::fprintf(stderr, "avatar-tool detect: %s\n", detector.error().c_str());
        return 1;
    }
    // The landmark cascade verifies the windows of grey photos (DetectorParams::grayFallback).
    if (landmarksPath.empty()) landmarksPath = findAsset(assets, "landmarks.bin");
    auto verifier = vision::LandmarkDetector::load(landmarksPath);
    if (!verifier) {
        std::fprintf(stderr, "avatar-tool detect: %s\n", verifier.error().c_str());
        return 1;
    }
    vision::Yuv420Image yuv;
    std::array<vision::Detection, 32> found;
    int failures = 0;
    for (const std::string& path : images) {
        auto rgb = loadRgb(path);
        if (!rgb) {
            std::fprintf(stderr, "avatar-tool detect: %s\n", rgb.error().c_str());
            ++failures;
            continue;
        }
        vision::rgbToYuv420(*rgb, yuv);
        const int n = detector->detect(yuv.view(), found, &*verifier);
        for (int i = 0; i < n; ++i)
            std::printf("%s,%d,%d,%d,%d,%.3f\n", path.c_str(), found[i].box.x, found[i].box.y,
                        found[i].box.w, found[i].box.h, found[i].score);
        if (!debugDir.empty()) {
            std::filesystem::create_directories(debugDir);
            const std::string stem = debugDir + "/" + std::filesystem::path(path).stem().string();
            RgbImage out = *rgb;
            for (const vision::Box& b : detector->blobs()) drawBox(out, b, 0, 128, 255, 1);
            for (int i = 0; i < n; ++i) drawBox(out, found[i].box, 255, 0, 0, 2);
            (void)savePng(stem + "_boxes.png", out);
            (void)savePng(stem + "_skin.png", detector->skinMap().view());
            GrayImage mask = detector->skinMask();
            for (int y = 0; y < mask.height(); ++y)
                for (int x = 0; x < mask.width(); ++x) mask(x, y) = mask(x, y) ? 255 : 0;
            (void)savePng(stem + "_mask.png", mask.view());
            std::fprintf(stderr, "%s: %zu blobs, %d windows\n", path.c_str(),
                         detector->blobs().size(), detector->windowsScored());
        }
    }
    return failures ? 1 : 0;
}

}  // namespace

AM_TOOL_COMMAND(detect, "detect IMAGE...", "print file,x,y,w,h,score per face", runDetect);

}  // namespace am::tool
