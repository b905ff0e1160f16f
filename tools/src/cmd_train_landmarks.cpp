// avatar-tool train-landmarks: the 68-point landmark cascade (vision/landmarks.h) from
// labelled photos (dlib imglab XML or IBUG .pts), or with --loo a leave-one-image-out
// evaluation of the same training (no file written).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "command.h"
#include "core/image_io.h"
#include "vision/landmarks.h"
#include "vision/skin_labels.h"

namespace am::tool {
namespace {

using vision::LandmarkTrainParams;

// Sets one training parameter from "--name value"; false when the name is unknown.
bool setParam(LandmarkTrainParams& p, const std::string& name, const char* v) {
    const float f = static_cast<float>(std::atof(v));
    const int i = std::atoi(v);
    if (name == "--stages")
        p.stages = i;
    else if (name == "--perturbations")
        p.perturbations = i;
    else if (name == "--shift")
        p.shift = f;
    else if (name == "--scale")
        p.scale = f;
    else if (name == "--aspect")
        p.aspect = f;
    else if (name == "--rotate")
        p.rotateDeg = f;
    else if (name == "--modes")
        p.modes = i;
    else if (name == "--ridge")
        p.ridge = f;
    else if (name == "--canonical")
        p.canonical = i;
    else if (name == "--margin")
        p.margin = i;
    else if (name == "--cells")
        p.cells = i;
    else if (name == "--bins")
        p.bins = i;
    else if (name == "--cell-first")
        p.cellFirst = f;
    else if (name == "--cell-last")
        p.cellLast = f;
    else if (name == "--passes")
        p.passes = i;
    else if (name == "--weight-bits")
        p.weightBits = i;
    else if (name == "--seed")
        p.seed = static_cast<uint32_t>(std::strtoul(v, nullptr, 10));
    else
        return false;
    return true;
}

vision::Shape68 toShape(const vision::LabelledFace& f) {
    vision::Shape68 s;
    for (int n = 0; n < 68; ++n) s[n] = {f.points[n][0], f.points[n][1]};
    return s;
}

// Leave-one-image-out: train on the other images, fit the held-out faces from their landmark
// boxes moved by a fixed set of offsets, print the NME per image and overall.
int leaveOneOut(const std::vector<vision::LabelledImage>& images,
                const LandmarkTrainParams& params) {
    // (dx, dy, scale) as shares of the box: centred, the four 10% shifts, 10% smaller and larger.
    // clang-format off
    const float offsets[][3] = {{0, 0, 1},       {0.1f, 0, 1},   {-0.1f, 0, 1}, {0, 0.1f, 1},
                                {0, -0.1f, 1},   {0, 0, 0.9f},   {0, 0, 1.1f},  {0.07f, 0.07f, 1.1f},
                                {-0.07f, 0.07f, 0.9f}};
    // clang-format on
    double total = 0;
    int count = 0;
    for (size_t held = 0; held < images.size(); ++held) {
        std::vector<vision::LabelledImage> train;
        for (size_t j = 0; j < images.size(); ++j)
            if (j != held) train.push_back(images[j]);
        auto model = vision::trainLandmarks(train, params);
        if (!model) {
            std::fprintf(stderr, "avatar-tool train-landmarks: %s\n", model.error().c_str());
            return 1;
        }
        auto grey = loadGray(images[held].path);
        if (!grey) {
            std::fprintf(stderr, "avatar-tool train-landmarks: %s\n", grey.error().c_str());
            return 1;
        }
        double sum = 0;
        int n = 0;
        for (const vision::LabelledFace& f : images[held].faces) {
            if (f.points.size() != 68) continue;
            const vision::Shape68 truth = toShape(f);
            const vision::Box lb = f.landmarkBox();
            for (const auto& o : offsets) {
                vision::Box b;
                b.w = static_cast<int>(std::lround(lb.w * o[2]));
                b.h = static_cast<int>(std::lround(lb.h * o[2]));
                b.x = static_cast<int>(std::lround(lb.x + 0.5f * (lb.w - b.w) + o[0] * lb.w));
                b.y = static_cast<int>(std::lround(lb.y + 0.5f * (lb.h - b.h) + o[1] * lb.h));
                vision::Shape68 shape;
                if (!model->fit(grey->view(), b, shape)) continue;
                sum += vision::landmarkNme(shape, truth);
                ++n;
            }
        }
        std::printf("%s: %d fits, NME %.4f\n", images[held].path.c_str(), n, n ? sum / n : 0.0);
        total += sum;
        count += n;
    }
    std::printf("leave-one-image-out: %d fits, NME %.4f\n", count, count ? total / count : 0.0);
    return 0;
}

int runTrainLandmarks(std::span<char*> args) {
    LandmarkTrainParams params;
    params.verbose = true;
    std::string out;
    bool loo = false;
    std::vector<std::string> labels;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        if (a == "--loo") {
            loo = true;
        } else if (a == "--no-mirror") {
            params.mirror = false;
        } else if (a.starts_with("--")) {
            if (i + 1 >= args.size()) {
                std::fprintf(stderr, "avatar-tool train-landmarks: %s needs a value\n", a.c_str());
                return 2;
            }
            if (!setParam(params, a, args[++i])) {
                std::fprintf(stderr, "avatar-tool train-landmarks: unknown option %s\n", a.c_str());
                return 2;
            }
        } else if (out.empty() && !loo) {
            out = a;
        } else {
            labels.push_back(a);
        }
    }
    if ((out.empty() && !loo) || labels.empty()) {
        std::fprintf(
            stderr,
            "usage: avatar-tool train-landmarks [--stages 5] [--perturbations 40] [--shift 0.15]\n"
            "         [--scale 0.15] [--aspect 0.05] [--rotate 20] [--modes 24] [--ridge 0.05]\n"
            "         [--canonical 64] [--margin 16] [--cells 3] [--bins 8] [--cell-first 14]\n"
            "         [--cell-last 4] [--passes 2] [--weight-bits 8] [--seed 1] [--no-mirror]\n"
            "         (OUT.bin | --loo) LABELS.xml|LABELS.pts...\n");
        return 2;
    }
    std::vector<vision::LabelledImage> images;
    for (const std::string& l : labels) {
        auto li = vision::loadLabels(l);
        if (!li) {
            std::fprintf(stderr, "avatar-tool train-landmarks: %s\n", li.error().c_str());
            return 1;
        }
        images.insert(images.end(), li->begin(), li->end());
    }
    if (loo) {
        params.verbose = false;
        return leaveOneOut(images, params);
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto model = vision::trainLandmarks(images, params);
    if (!model) {
        std::fprintf(stderr, "avatar-tool train-landmarks: %s\n", model.error().c_str());
        return 1;
    }
    if (auto st = model->save(out); !st) {
        std::fprintf(stderr, "avatar-tool train-landmarks: %s\n", st.error().c_str());
        return 1;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s: %d stages, trained in %.1f s\n", out.c_str(), model->stages(), s);
    return 0;
}

[[maybe_unused]] const bool registeredTrainLandmarks = registerCommand(
    {"train-landmarks", "train-landmarks [OPTIONS] (OUT.bin | --loo) LABELS...",
     "train the 68-point landmark cascade from labelled photos", runTrainLandmarks});

}  // namespace
}  // namespace am::tool
