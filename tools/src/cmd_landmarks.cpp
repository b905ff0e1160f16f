// avatar-tool landmarks: the 17 feature points (core/features.h) of the best face in still
// images, one line "file,name,x,y" per point in the order of kFeatureNames (no header line).
// The face comes from the FaceDetector (as avatar-tool detect finds it), or from --box; the
// landmark cascade (assets/landmarks.bin) fits its 68 points in the luma plane.
//
// Exit code: 0 when every image gave its points, 1 when a file could not be read (or the
// models could not be loaded), 3 when some image had no face (and nothing worse happened),
// 2 on bad usage. Each failure is one line on stderr.
#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "assets.h"
#include "command.h"
#include "core/image_io.h"
#include "vision/face_detector.h"
#include "vision/landmarks.h"

namespace am::tool {
namespace {

void drawCross(RgbImage& img, float fx, float fy, int r, uint8_t red, uint8_t green) {
    const int x = static_cast<int>(std::lround(fx)), y = static_cast<int>(std::lround(fy));
    for (int k = -r; k <= r; ++k)
        for (const auto& [px, py] : {std::pair{x + k, y}, std::pair{x, y + k}}) {
            if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
            uint8_t* p = img.row(py) + 3 * px;
            p[0] = red;
            p[1] = green;
            p[2] = 0;
        }
}

// "x,y,w,h": exactly four integers within an image's size limit; a value past 32 bits or
// anything after the fourth is an error, not wrapped or ignored.
bool parseBox(std::string_view text, vision::Box& box) {
    int* fields[4] = {&box.x, &box.y, &box.w, &box.h};
    for (int i = 0; i < 4; ++i) {
        const size_t comma = i < 3 ? text.find(',') : text.size();
        if (comma == std::string_view::npos) return false;
        const std::string_view item = text.substr(0, comma);
        int value = 0;
        const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
        if (item.empty() || ec != std::errc() || end != item.data() + item.size() ||
            value < (i < 2 ? 0 : 1) || value > kMaxImageSide)
            return false;
        *fields[i] = value;
        text.remove_prefix(std::min(comma + 1, text.size()));
    }
    return true;
}

int runLandmarks(std::span<char*> args) {
    std::string assets, modelPath, debugDir;
    bool haveBox = false;
    vision::Box box;
    std::vector<std::string> images;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        if (a == "--assets" || a == "--model" || a == "--box" || a == "--debug") {
            if (i + 1 >= args.size()) {
                std::fprintf(stderr, "avatar-tool landmarks: %s needs a value\n", a.c_str());
                return 2;
            }
            const char* v = args[++i];
            if (a == "--assets")
                assets = v;
            else if (a == "--model")
                modelPath = v;
            else if (a == "--debug")
                debugDir = v;
            else if (!parseBox(v, box)) {
                std::fprintf(stderr,
                             "avatar-tool landmarks: --box '%s': expected x,y,w,h (four integers, "
                             "x and y from 0, w and h from 1, each at most %d)\n",
                             v, kMaxImageSide);
                return 2;
            } else {
                haveBox = true;
            }
        } else if (a.starts_with("--")) {
            std::fprintf(stderr, "avatar-tool landmarks: unknown option %s\n", a.c_str());
            return 2;
        } else {
            images.push_back(a);
        }
    }
    if (images.empty()) {
        std::fprintf(stderr,
                     "usage: avatar-tool landmarks [--assets DIR] [--model FILE] [--box x,y,w,h] "
                     "[--debug DIR] IMAGE...\n");
        return 2;
    }
    if (modelPath.empty()) modelPath = findAsset(assets, "landmarks.bin");
    auto model = vision::LandmarkDetector::load(modelPath);
    if (!model) {
        std::fprintf(stderr, "avatar-tool landmarks: %s\n", model.error().c_str());
        return 1;
    }
    std::optional<vision::FaceDetector> detector;
    if (!haveBox) {
        auto d = vision::FaceDetector::load(findAsset(assets, "skin_ht.bin"),
                                            findAsset(assets, "eigenfaces.bin"), {});
        if (!d) {
            std::fprintf(stderr, "avatar-tool landmarks: %s\n", d.error().c_str());
            return 1;
        }
        detector = std::move(*d);
    }
    vision::Yuv420Image yuv;
    int badFiles = 0, noFace = 0;
    for (const std::string& path : images) {
        auto rgb = loadRgb(path);
        if (!rgb) {
            std::fprintf(stderr, "avatar-tool landmarks: %s\n", rgb.error().c_str());
            ++badFiles;
            continue;
        }
        vision::rgbToYuv420(*rgb, yuv);
        vision::Box face = box;
        if (detector) {
            const std::optional<vision::Detection> best = detector->detectBest(yuv.view());
            if (!best) {
                std::fprintf(stderr, "avatar-tool landmarks: %s: no face found\n", path.c_str());
                ++noFace;
                continue;
            }
            // The detector's box is used as it is: on the 8 labelled photo faces it finds, its
            // size is the landmark box's (mean ratio 1.0) with no common offset, so there was
            // no bias to narrow away (tests/vision/test_landmarks.cpp prints them).
            face = best->box;
        }
        vision::Shape68 shape;
        if (const Status st = model->fit(yuv.view().y, face, shape); !st) {
            std::fprintf(stderr, "avatar-tool landmarks: %s: %s\n", path.c_str(),
                         st.error().c_str());
            ++noFace;
            continue;
        }
        const auto features = vision::featurePoints(shape);
        for (int k = 0; k < kFeatureCount; ++k)
            std::printf("%s,%.*s,%.1f,%.1f\n", path.c_str(),
                        static_cast<int>(kFeatureNames[k].size()), kFeatureNames[k].data(),
                        features[k].x(), features[k].y());
        if (!debugDir.empty()) {
            std::filesystem::create_directories(debugDir);
            RgbImage out = *rgb;
            for (const Eigen::Vector2f& p : shape) drawCross(out, p.x(), p.y(), 1, 0, 255);
            for (const Eigen::Vector2f& p : features) drawCross(out, p.x(), p.y(), 2, 255, 0);
            const std::string png =
                debugDir + "/" + std::filesystem::path(path).stem().string() + "_landmarks.png";
            if (const Status st = savePng(png, out); !st)
                std::fprintf(stderr, "avatar-tool landmarks: %s\n", st.error().c_str());
        }
    }
    if (badFiles) return 1;
    return noFace ? 3 : 0;
}

[[maybe_unused]] const bool registeredLandmarks =
    registerCommand({"landmarks", "landmarks [--box x,y,w,h] IMAGE...",
                     "print file,name,x,y per feature point of the best face", runLandmarks});

}  // namespace
}  // namespace am::tool
