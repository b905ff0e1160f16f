// avatar-tool train-eigenfaces: mean face + K eigenfaces + template weights from folders
// of face crops.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "command.h"
#include "core/image_io.h"
#include "vision/eigenface.h"

namespace am::tool {
namespace {

struct Source {
    std::string dir;
    float x = 0, y = 0, w = 1, h = 1;  // the face box inside each crop, relative
};

bool parseSource(const std::string& spec, Source& s) {
    const size_t colon = spec.rfind(':');
    s.dir = spec;
    if (colon == std::string::npos) return true;
    s.dir = spec.substr(0, colon);
    return std::sscanf(spec.c_str() + colon + 1, "%f,%f,%f,%f", &s.x, &s.y, &s.w, &s.h) == 4 &&
           s.w > 0 && s.h > 0;
}

bool isImage(const std::filesystem::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), ::tolower);
    return e == ".pgm" || e == ".png" || e == ".jpg" || e == ".jpeg";
}

int runTrainEigenfaces(std::span<char*> args) {
    std::string out = "assets/eigenfaces.bin";
    int k = 70, size = 32, templates = 16;
    bool mirror = true;
    uint16_t flags = 0;
    vision::BoxF inner{0.0f, 0.0f, 1.0f, 1.0f};
    std::vector<Source> sources;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        auto next = [&]() -> const char* { return i + 1 < args.size() ? args[++i] : nullptr; };
        if (a == "--out" || a == "--k" || a == "--size" || a == "--templates" || a == "--inner") {
            const char* v = next();
            if (!v) {
                std::fprintf(stderr, "avatar-tool train-eigenfaces: %s needs a value\n", a.c_str());
                return 2;
            }
            if (a == "--out")
                out = v;
            else if (a == "--k")
                k = std::atoi(v);
            else if (a == "--size")
                size = std::atoi(v);
            else if (a == "--inner") {
                if (std::sscanf(v, "%f,%f,%f,%f", &inner.x, &inner.y, &inner.w, &inner.h) != 4) {
                    std::fprintf(stderr, "avatar-tool train-eigenfaces: --inner expects x,y,w,h\n");
                    return 2;
                }
            } else
                templates = std::atoi(v);
        } else if (a == "--no-mirror") {
            mirror = false;
        } else if (a == "--ellipse") {
            flags |= vision::kPatchEllipse;
        } else if (a == "--equalise") {
            flags |= vision::kPatchEqualise;
        } else if (a == "--plane") {
            flags |= vision::kPatchPlane;
        } else if (a.starts_with("--")) {
            std::fprintf(stderr, "avatar-tool train-eigenfaces: unknown option %s\n", a.c_str());
            return 2;
        } else {
            Source s;
            if (!parseSource(a, s)) {
                std::fprintf(stderr, "avatar-tool train-eigenfaces: %s: expected DIR[:x,y,w,h]\n",
                             a.c_str());
                return 2;
            }
            sources.push_back(s);
        }
    }
    if (sources.empty()) {
        std::fprintf(stderr,
                     "usage: avatar-tool train-eigenfaces [--out FILE] [--k 70] [--size 32] "
                     "[--templates 16] [--inner x,y,w,h] [--no-mirror] [--ellipse] [--equalise]\n"
                     "       [--plane]\n"
                     "       DIR[:x,y,w,h]...\n"
                     "  x,y,w,h: the face box (68-landmark box) inside each crop, as fractions\n");
        return 2;
    }
    std::vector<std::vector<float>> faces;
    vision::IntegralImage integral;
    for (const Source& s : sources) {
        std::vector<std::filesystem::path> files;
        std::error_code ec;
        for (auto it = std::filesystem::recursive_directory_iterator(s.dir, ec);
             !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
            if (it->is_regular_file() && isImage(it->path())) files.push_back(it->path());
        if (ec || files.empty()) {
            std::fprintf(stderr, "avatar-tool train-eigenfaces: %s: no images (%s)\n",
                         s.dir.c_str(), ec ? ec.message().c_str() : "empty");
            return 1;
        }
        std::sort(files.begin(), files.end());
        for (const auto& f : files) {
            auto img = loadGray(f.string());
            if (!img) {
                std::fprintf(stderr, "avatar-tool train-eigenfaces: %s\n", img.error().c_str());
                return 1;
            }
            integral.compute(img->view());
            const float W = static_cast<float>(img->width()), H = static_cast<float>(img->height());
            const vision::BoxF face{s.x * W, s.y * H, s.w * W, s.h * H};
            const vision::BoxF box{face.x + inner.x * face.w, face.y + inner.y * face.h,
                                   inner.w * face.w, inner.h * face.h};
            std::vector<float> patch(static_cast<size_t>(size) * size);
            vision::samplePatch(integral, box, size, patch);
            if (vision::preparePatch(patch, size, flags) <= 0) continue;
            faces.push_back(patch);
            if (mirror) {
                for (int y = 0; y < size; ++y)
                    std::reverse(patch.begin() + y * size, patch.begin() + (y + 1) * size);
                faces.push_back(patch);
            }
        }
        std::printf("%s: %zu images\n", s.dir.c_str(), files.size());
    }
    auto eigen = vision::Eigenfaces::train(faces, size, k, templates, flags, inner);
    if (!eigen) {
        std::fprintf(stderr, "avatar-tool train-eigenfaces: %s\n", eigen.error().c_str());
        return 1;
    }
    if (auto st = eigen->save(out); !st) {
        std::fprintf(stderr, "avatar-tool train-eigenfaces: %s\n", st.error().c_str());
        return 1;
    }
    // Training-set statistics, a guide for the detector thresholds.
    std::vector<float> w(eigen->count()), dffs, dist;
    for (const auto& f : faces) {
        const vision::EigenScore sc = eigen->score(f, eigen->count(), w);
        dffs.push_back(sc.dffs);
        dist.push_back(sc.templateDist);
    }
    std::sort(dffs.begin(), dffs.end());
    std::sort(dist.begin(), dist.end());
    const size_t n = dffs.size();
    double energy = 0, kept = 0;
    for (float l : eigen->eigenvalues()) kept += l;
    (void)energy;
    std::printf(
        "%s: %zu faces (%s), %dx%d, K=%d, %d templates; training DFFS median %.3f p95 %.3f, "
        "template distance median %.3f p95 %.3f\n",
        out.c_str(), n, mirror ? "with mirrors" : "no mirrors", size, size, eigen->count(),
        eigen->templateCount(), dffs[n / 2], dffs[n * 95 / 100], dist[n / 2], dist[n * 95 / 100]);
    return 0;
}

[[maybe_unused]] const bool registeredTrainEigenfaces =
    registerCommand({"train-eigenfaces", "train-eigenfaces [--out FILE] [--k K] DIR[:x,y,w,h]...",
                     "build the eigenface basis from folders of face crops", runTrainEigenfaces});

}  // namespace
}  // namespace am::tool
