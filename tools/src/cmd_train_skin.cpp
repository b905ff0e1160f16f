// avatar-tool train-skin: the HT skin table from photos with 68-point landmarks.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "command.h"
#include "core/image_io.h"
#include "vision/skin.h"
#include "vision/skin_labels.h"

namespace am::tool {
namespace {

int runTrainSkin(std::span<char*> args) {
    std::string out = "assets/skin_ht.bin";
    std::vector<std::string> labels, excludes;
    vision::SkinTrainer::Options options;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        auto next = [&]() -> const char* { return i + 1 < args.size() ? args[++i] : nullptr; };
        if (a == "--out" || a == "--exclude" || a == "--sigma") {
            const char* v = next();
            if (!v) {
                std::fprintf(stderr, "avatar-tool train-skin: %s needs a value\n", a.c_str());
                return 2;
            }
            if (a == "--out")
                out = v;
            else if (a == "--exclude")
                excludes.emplace_back(v);
            else
                options.smoothSigmaBins = std::atof(v);
        } else if (a.starts_with("--")) {
            std::fprintf(stderr, "avatar-tool train-skin: unknown option %s\n", a.c_str());
            return 2;
        } else {
            labels.push_back(a);
        }
    }
    if (labels.empty()) {
        std::fprintf(stderr,
                     "usage: avatar-tool train-skin [--out FILE] [--exclude IMAGE_NAME]... "
                     "[--sigma BINS] LABELS.xml|LABELS.pts...\n");
        return 2;
    }
    vision::SkinTrainer trainer;
    vision::Yuv420Image yuv;
    GrayImage mask;
    int images = 0, faces = 0;
    for (const std::string& l : labels) {
        auto set = vision::loadLabels(l);
        if (!set) {
            std::fprintf(stderr, "avatar-tool train-skin: %s\n", set.error().c_str());
            return 1;
        }
        for (const vision::LabelledImage& img : *set) {
            const std::string name = std::filesystem::path(img.path).filename().string();
            bool skip = false;
            for (const std::string& e : excludes) skip = skip || name == e;
            if (skip) continue;
            auto rgb = loadRgb(img.path);
            if (!rgb) {
                std::fprintf(stderr, "avatar-tool train-skin: %s\n", rgb.error().c_str());
                return 1;
            }
            vision::rgbToYuv420(*rgb, yuv);
            mask.resize(yuv.u.width(), yuv.u.height());
            mask.fill(0);
            int used = 0;
            for (const vision::LabelledFace& f : img.faces) {
                if (f.points.size() != 68) continue;
                vision::rasteriseSkin(f, 2.0f, mask);
                ++used;
            }
            if (used == 0) continue;
            trainer.addImage(yuv.view(), mask.view());
            ++images;
            faces += used;
            std::printf("%s: %d faces\n", img.path.c_str(), used);
        }
    }
    auto model = trainer.build(options);
    if (!model) {
        std::fprintf(stderr, "avatar-tool train-skin: %s\n", model.error().c_str());
        return 1;
    }
    if (auto s = model->save(out); !s) {
        std::fprintf(stderr, "avatar-tool train-skin: %s\n", s.error().c_str());
        return 1;
    }
    const vision::SkinGate& g = model->gate();
    std::printf(
        "%s: %d images, %d faces, %llu skin of %llu pixels; gate chroma %d..%d luma %d..%d\n",
        out.c_str(), images, faces, static_cast<unsigned long long>(trainer.skinCount()),
        static_cast<unsigned long long>(trainer.allCount()), g.minChroma, g.maxChroma, g.minLuma,
        g.maxLuma);
    return 0;
}

// AM_TOOL_COMMAND names a command after a C++ identifier, which cannot hold the '-' of
// "train-skin", so this registers the command directly.
[[maybe_unused]] const bool registeredTrainSkin =
    registerCommand({"train-skin", "train-skin [--out FILE] LABELS...",
                     "build the HT skin table from landmark-labelled photos", runTrainSkin});

}  // namespace
}  // namespace am::tool
