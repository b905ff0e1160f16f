#include "vision/face_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include "motion_map.h"
#include "param_table.h"

namespace am::vision {

namespace {

using DP = DetectorParams;
// The ranges of DetectorParams (face_detector.h); also the names setDetectorParam() knows.
constexpr ParamRange<DP> kDetectorRanges[] = {
    {"maskMaxWidth", &DP::maskMaxWidth, 40, 640},
    {"skinMinSaturation", &DP::skinMinSaturation, 0, 1},
    {"skinThreshold", &DP::skinThreshold, 1, 255},
    {"morphRadius", &DP::morphRadius, 0, 3},
    {"minBlobArea", &DP::minBlobArea, 1, 10000},
    {"maxBlobAspect", &DP::maxBlobAspect, 1, 10},
    {"maxBlobs", &DP::maxBlobs, 1, 64},
    {"minFaceWidth", &DP::minFaceWidth, 16, 1000},
    {"faceAspect", &DP::faceAspect, 0.8, 1.4},
    {"minFaceFraction", &DP::minFaceFraction, 0.2, 1},
    {"maxFaceFraction", &DP::maxFaceFraction, 1, 2},
    {"maxDrop", &DP::maxDrop, 0, 4},
    {"scaleStep", &DP::scaleStep, 1.05, 1.5},
    {"positionStep", &DP::positionStep, 0.05, 0.5},
    {"maxWindowsPerBlob", &DP::maxWindowsPerBlob, 10, 5000},
    {"lumaMaxWidth", &DP::lumaMaxWidth, 160, 4096},
    {"eigenCount", &DP::eigenCount, 1, 70},
    {"maxDffs", &DP::maxDffs, 0, 1},
    {"maxTemplateDistance", &DP::maxTemplateDistance, 0, 2},
    {"minContrast", &DP::minContrast, 0, 64},
    {"grayFallback", &DP::grayFallback, 0, 1},
    {"grayMaxWindows", &DP::grayMaxWindows, 100, 20000},
    {"grayMaxVerified", &DP::grayMaxVerified, 1, 1000},
    {"grayMaxDrift", &DP::grayMaxDrift, 0, 1},
    {"grayMinEyeContrast", &DP::grayMinEyeContrast, -1, 1},
    {"grayGrowFactor", &DP::grayGrowFactor, 0, 4},
    {"motionCloseRadius", &DP::motionCloseRadius, 0, 8},
    {"maxFacesPerBlob", &DP::maxFacesPerBlob, 1, 8},
    {"nmsIou", &DP::nmsIou, 0, 1},
};

}  // namespace

Status validate(const DetectorParams& params) {
    return checkRanges<DetectorParams>("face detector", params, kDetectorRanges);
}

Status setDetectorParam(DetectorParams& p, std::string_view key, std::string_view value) {
    const std::string text(value);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end == nullptr || *end != '\0')
        return fail("detector parameter " + std::string(key) + ": '" + text + "' is not a number");
    for (const ParamRange<DP>& r : kDetectorRanges) {
        if (r.name != key) continue;
        r.set(p, v);
        return {};
    }
    return fail("detector parameter '" + std::string(key) + "': unknown");
}

Result<FaceDetector> FaceDetector::load(const std::string& skinPath, const std::string& eigenPath,
                                        const DetectorParams& params) {
    auto skin = SkinModel::load(skinPath);
    if (!skin) return fail(skin.error());
    auto eigen = Eigenfaces::load(eigenPath);
    if (!eigen) return fail(eigen.error());
    return create(std::move(*skin), std::move(*eigen), params);
}

Result<FaceDetector> FaceDetector::create(SkinModel skin, Eigenfaces eigen,
                                          const DetectorParams& params) {
    if (skin.empty()) return fail("face detector: no skin table");
    if (eigen.count() < 1) return fail("face detector: no eigenfaces");
    if (Status st = validate(params); !st) return fail(st.error());
    FaceDetector d;
    d.params_ = params;
    d.params_.eigenCount = std::clamp(params.eigenCount, 1, eigen.count());
    d.skin_ = std::move(skin);
    d.skin_.setMinSaturation(params.skinMinSaturation);
    d.eigen_ = std::move(eigen);
    d.patch_.resize(static_cast<size_t>(d.eigen_.pixels()));
    d.weights_.resize(static_cast<size_t>(d.eigen_.count()));
    d.candidates_.reserve(static_cast<size_t>(params.maxBlobs) * params.maxWindowsPerBlob + 64);
    d.kept_.reserve(d.candidates_.capacity());
    d.blobBoxes_.reserve(static_cast<size_t>(params.maxBlobs));
    d.blobList_.reserve(8192);  // connected components of a 160x120 mask; grows only beyond
    return d;
}

namespace {

// Binary erosion (op = min) or dilation (op = max) by a (2r+1)^2 square, separable.
template <bool Dilate>
void morph(const GrayImage& in, GrayImage& tmp, GrayImage& out, int r) {
    const int w = in.width(), h = in.height();
    tmp.resize(w, h);
    out.resize(w, h);
    for (int y = 0; y < h; ++y) {
        const uint8_t* s = in.row(y);
        uint8_t* d = tmp.row(y);
        for (int x = 0; x < w; ++x) {
            uint8_t v = Dilate ? 0 : 1;
            const int x0 = std::max(0, x - r), x1 = std::min(w - 1, x + r);
            for (int k = x0; k <= x1; ++k) v = Dilate ? std::max(v, s[k]) : std::min(v, s[k]);
            d[x] = v;
        }
    }
    for (int y = 0; y < h; ++y) {
        const int y0 = std::max(0, y - r), y1 = std::min(h - 1, y + r);
        uint8_t* d = out.row(y);
        std::copy_n(tmp.row(y0), w, d);
        for (int k = y0 + 1; k <= y1; ++k) {
            const uint8_t* s = tmp.row(k);
            for (int x = 0; x < w; ++x) d[x] = Dilate ? std::max(d[x], s[x]) : std::min(d[x], s[x]);
        }
    }
}

int findRoot(std::vector<int>& parent, int i) {
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

}  // namespace

void FaceDetector::buildMask() {
    const int w = prob_.width(), h = prob_.height();
    mask_.resize(w, h);
    const auto thr = static_cast<uint8_t>(std::clamp(params_.skinThreshold, 1, 255));
    for (int y = 0; y < h; ++y) {
        const uint8_t* p = prob_.row(y);
        uint8_t* m = mask_.row(y);
        for (int x = 0; x < w; ++x) m[x] = p[x] >= thr ? 1 : 0;
    }
    cleanMask();
}

void FaceDetector::cleanMask() {
    const int r = std::clamp(params_.morphRadius, 0, 3);
    if (r == 0) return;
    // Open (remove specks), then close (fill eyes, mouth and small gaps).
    morph<false>(mask_, tmp_, luma_, r);
    morph<true>(luma_, tmp_, mask_, r);
    morph<true>(mask_, tmp_, luma_, r);
    morph<false>(luma_, tmp_, mask_, r);
}

void FaceDetector::findBlobs() {
    const int w = mask_.width(), h = mask_.height();
    const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
    if (labels_.size() < n) {
        labels_.resize(n);
        parent_.resize(n);
    }
    int next = 0;
    for (int y = 0; y < h; ++y) {
        const uint8_t* m = mask_.row(y);
        for (int x = 0; x < w; ++x) {
            int& l = labels_[static_cast<size_t>(y) * w + x];
            l = -1;
            if (!m[x]) continue;
            const int left = x > 0 ? labels_[static_cast<size_t>(y) * w + x - 1] : -1;
            const int up = y > 0 ? labels_[static_cast<size_t>(y - 1) * w + x] : -1;
            if (left < 0 && up < 0) {
                parent_[next] = next;
                l = next++;
            } else if (left >= 0 && up >= 0) {
                const int a = findRoot(parent_, left), b = findRoot(parent_, up);
                l = std::min(a, b);
                parent_[std::max(a, b)] = l;
            } else {
                l = left >= 0 ? left : up;
            }
        }
    }
    blobList_.assign(static_cast<size_t>(next), Blob{w, h, -1, -1, 0});  // capacity reused
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int l = labels_[static_cast<size_t>(y) * w + x];
            if (l < 0) continue;
            Blob& b = blobList_[findRoot(parent_, l)];
            b.minX = std::min(b.minX, x);
            b.minY = std::min(b.minY, y);
            b.maxX = std::max(b.maxX, x);
            b.maxY = std::max(b.maxY, y);
            ++b.area;
        }
    // Keep plausible blobs, largest first.
    auto bad = [&](const Blob& b) {
        if (b.area < std::max(1, params_.minBlobArea)) return true;
        const float bw = static_cast<float>(b.maxX - b.minX + 1),
                    bh = static_cast<float>(b.maxY - b.minY + 1);
        const float aspect = bh / bw;
        return aspect > params_.maxBlobAspect || aspect < 1.0f / params_.maxBlobAspect;
    };
    blobList_.erase(std::remove_if(blobList_.begin(), blobList_.end(), bad), blobList_.end());
    std::sort(blobList_.begin(), blobList_.end(),
              [](const Blob& a, const Blob& b) { return a.area > b.area; });
    if (static_cast<int>(blobList_.size()) > params_.maxBlobs) blobList_.resize(params_.maxBlobs);
    blobBoxes_.clear();
    const int cell = maskCellPx_;
    for (const Blob& b : blobList_)
        blobBoxes_.push_back(Box{b.minX * cell, b.minY * cell, (b.maxX - b.minX + 1) * cell,
                                 (b.maxY - b.minY + 1) * cell});
}

void FaceDetector::prepareLuma(const YuvView& frame) {
    const int w = frame.y.width(), h = frame.y.height();
    lumaScale_ = std::max(1, (w + params_.lumaMaxWidth - 1) / params_.lumaMaxWidth);
    if (lumaScale_ == 1) {
        integral_.compute(frame.y);
        return;
    }
    const int s = lumaScale_, dw = w / s, dh = h / s;
    luma_.resize(dw, dh);
    const unsigned area = static_cast<unsigned>(s * s);
    for (int y = 0; y < dh; ++y) {
        uint8_t* d = luma_.row(y);
        for (int x = 0; x < dw; ++x) {
            unsigned sum = 0;
            for (int j = 0; j < s; ++j) {
                const uint8_t* src = frame.y.row(y * s + j) + x * s;
                for (int i = 0; i < s; ++i) sum += src[i];
            }
            d[x] = static_cast<uint8_t>(sum / area);
        }
    }
    integral_.compute(luma_.view());
}

void FaceDetector::sortWidestFirst() {
    std::sort(kept_.begin(), kept_.end(), [](const Candidate& a, const Candidate& c) {
        return a.box.w != c.box.w ? a.box.w > c.box.w : a.score > c.score;
    });
}

bool FaceDetector::scoreWindow(const BoxF& box, float& score) {
    ++windowsScored_;
    const int size = eigen_.size();
    samplePatch(integral_, eigen_.innerOf(box), size, patch_);
    if (eigen_.prepare(patch_) < params_.minContrast) return false;
    const EigenScore s = eigen_.score(patch_, params_.eigenCount, weights_);
    if (s.dffs > params_.maxDffs || s.templateDist > params_.maxTemplateDistance) return false;
    score = 1.0f - 0.5f * (s.dffs / std::max(params_.maxDffs, 1e-6f) +
                           s.templateDist / std::max(params_.maxTemplateDistance, 1e-6f));
    score = std::clamp(score, 0.0f, 1.0f);
    return true;
}

bool FaceDetector::overlaps(const BoxF& c, const BoxF& k) const {
    const float cx = c.x + 0.5f * c.w, cy = c.y + 0.5f * c.h;
    const bool centreInside = cx >= k.x && cx <= k.x + k.w && cy >= k.y && cy <= k.y + k.h;
    return centreInside || iou(c, k) > params_.nmsIou;
}

bool FaceDetector::overlapsKept(const BoxF& c, size_t from) const {
    for (size_t i = from; i < kept_.size(); ++i)
        if (overlaps(c, kept_[i].box)) return true;
    return false;
}

float FaceDetector::iou(const BoxF& a, const BoxF& b) {
    const float x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
    const float x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
    const float inter = std::max(0.0f, x1 - x0) * std::max(0.0f, y1 - y0);
    const float uni = a.w * a.h + b.w * b.h - inter;
    return uni > 0 ? inter / uni : 0.0f;
}

bool FaceDetector::achromatic(const YuvView& frame) const {
    // Sample the chroma planes on a coarse grid.
    const int cw = frame.u.width(), ch = frame.u.height();
    const int step = std::max(1, std::min(cw, ch) / 64);
    int total = 0, coloured = 0;
    for (int y = 0; y < ch; y += step) {
        const uint8_t* u = frame.u.row(y);
        const uint8_t* v = frame.v.row(y);
        for (int x = 0; x < cw; x += step) {
            ++total;
            coloured += chromaMagnitude(u[x], v[x]) >= 4.0f ? 1 : 0;
        }
    }
    return total > 0 && coloured * 100 < total;
}

void FaceDetector::searchBlob(const BoxF& b, float minW, int maxWindows, bool wholeFrame,
                              float grow) {
    candidates_.clear();
    const float imgW = static_cast<float>(integral_.width()),
                imgH = static_cast<float>(integral_.height());
    const float wRef = std::min(b.w, b.h / params_.faceAspect);
    const float wFrame = 0.9f * std::min(imgW, imgH / params_.faceAspect);
    const float wMax = wholeFrame ? wRef * 0.9f
                       : grow > 0 ? std::min(grow * wRef, wFrame)
                                  : wRef * params_.maxFaceFraction;
    const float wMin = std::max(minW, wholeFrame ? 0.0f : wRef * params_.minFaceFraction);
    if (wMax < minW) return;
    const float maxDrop = wholeFrame ? 1e9f : params_.maxDrop;
    // Count windows first, so big blobs get coarser steps instead of unbounded work.
    auto windowsAt = [&](float w, float stepScale, int& nx, int& ny, float& x0, float& y0,
                         float& step) {
        const float h = w * params_.faceAspect;
        step = std::max(1.0f, params_.positionStep * w * stepScale);
        x0 = b.x - 0.15f * w;
        y0 = b.y - 0.15f * h;
        const float x1 = b.x + b.w - 0.85f * w;
        const float y1 = std::min(b.y + b.h - 0.85f * h, b.y + maxDrop * w);
        // A window wider than the blob is centred on it; a grown one (the blob a part of
        // the face) is also moved by up to a fifth of its size each way.
        const float slide = grow > 0 ? 0.2f : 0.0f;
        if (x1 < x0) {
            x0 = b.x + 0.5f * (b.w - w) - slide * w;
            nx = static_cast<int>(2 * slide * w / step) + 1;
        } else {
            nx = static_cast<int>((x1 - x0) / step) + 1;
        }
        if (y1 < y0) {
            y0 = b.y + 0.5f * (b.h - h) - slide * h;
            ny = static_cast<int>(2 * slide * h / step) + 1;
        } else {
            ny = static_cast<int>((y1 - y0) / step) + 1;
        }
    };
    int total = 0;
    for (float w = wMax; w >= wMin; w /= params_.scaleStep) {
        int nx, ny;
        float x0, y0, step;
        windowsAt(w, 1.0f, nx, ny, x0, y0, step);
        total += nx * ny;
    }
    const float stepScale =
        total > maxWindows ? std::sqrt(static_cast<float>(total) / static_cast<float>(maxWindows))
                           : 1.0f;
    for (float w = wMax; w >= wMin; w /= params_.scaleStep) {
        int nx, ny;
        float x0, y0, step;
        windowsAt(w, stepScale, nx, ny, x0, y0, step);
        const float h = w * params_.faceAspect;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const BoxF box{x0 + i * step, y0 + j * step, w, h};
                // Most of the window inside the image.
                if (box.x < -0.1f * w || box.y < -0.1f * h || box.x + 0.9f * w > imgW ||
                    box.y + 0.9f * h > imgH)
                    continue;
                float score = 0;
                if (scoreWindow(box, score)) candidates_.push_back({box, score});
            }
    }
    // The blob's best windows: greedy non-maximum suppression, best first.
    std::sort(candidates_.begin(), candidates_.end(),
              [](const Candidate& a, const Candidate& c) { return a.score > c.score; });
    const size_t blobStart = kept_.size();
    if (grow > 0) {
        // The best window of each scale (candidates_ is sorted best first).
        for (const Candidate& c : candidates_) {
            bool seen = false;
            for (size_t i = blobStart; i < kept_.size(); ++i)
                seen = seen || kept_[i].box.w == c.box.w;
            if (!seen) kept_.push_back(c);
        }
        return;
    }
    const int keep = std::max(1, wholeFrame ? params_.grayMaxVerified : params_.maxFacesPerBlob);
    for (const Candidate& c : candidates_) {
        if (static_cast<int>(kept_.size() - blobStart) >= keep) break;
        if (!overlapsKept(c.box, blobStart)) kept_.push_back(c);
    }
}

void FaceDetector::verifyGrey(GrayView luma, LandmarkDetector& verifier, size_t from) {
    const float ls = static_cast<float>(lumaScale_);
    size_t n = from;
    for (size_t k = from; k < kept_.size(); ++k) {
        const Candidate c = kept_[k];
        const Box box{static_cast<int>(std::lround(c.box.x * ls)),
                      static_cast<int>(std::lround(c.box.y * ls)),
                      static_cast<int>(std::lround(c.box.w * ls)),
                      static_cast<int>(std::lround(c.box.h * ls))};
        if (!verifier.fit(luma, box, shape_)) continue;
        if (eyeContrast(luma, shape_) < params_.grayMinEyeContrast) continue;
        if (!(verifier.fixedPointDrift(luma, shape_, refit_) <= params_.grayMaxDrift)) continue;
        const Box face = shapeBox(refit_);
        kept_[n++] = Candidate{BoxF{face.x / ls, face.y / ls, face.w / ls, face.h / ls}, c.score};
    }
    kept_.resize(n);
}

void FaceDetector::growGrey(GrayView luma, LandmarkDetector& verifier, float minW) {
    if (!(params_.grayGrowFactor > 0) || kept_.empty()) return;
    sortWidestFirst();
    std::array<BoxF, kGrowAround> around;
    const size_t n = std::min(around.size(), kept_.size());
    for (size_t i = 0; i < n; ++i) around[i] = kept_[i].box;
    for (size_t i = 0; i < n; ++i) {
        const size_t from = kept_.size();
        searchBlob(around[i], minW, std::max(1, params_.maxWindowsPerBlob), false,
                   params_.grayGrowFactor);
        verifyGrey(luma, verifier, from);
    }
}

bool FaceDetector::useMotion(const MotionMap& motion) {
    const GrayImage& m = motion.mask();
    if (!motion.ready() || m.empty()) return false;
    // A turning head moves at its outline and features, not across its smooth cheeks: a close
    // joins those parts into one blob the size of the face.
    const int r = std::clamp(params_.motionCloseRadius, 0, 8);
    mask_.resize(m.width(), m.height());
    for (int y = 0; y < m.height(); ++y) std::copy_n(m.row(y), m.width(), mask_.row(y));
    if (r > 0) {
        morph<true>(mask_, tmp_, luma_, r);
        morph<false>(luma_, tmp_, mask_, r);
    }
    maskCellPx_ = motion.cell();
    findBlobs();
    return !blobBoxes_.empty();
}

int FaceDetector::detect(const YuvView& frame, std::span<Detection> out, LandmarkDetector* verifier,
                         const MotionMap* motion) {
    return detect(frame, out, verifier, motion, nullptr);
}

int FaceDetector::detectElsewhere(const YuvView& frame, std::span<Detection> out, const Box& face,
                                  LandmarkDetector* verifier, const MotionMap* motion) {
    return detect(frame, out, verifier, motion, &face);
}

int FaceDetector::detect(const YuvView& frame, std::span<Detection> out, LandmarkDetector* verifier,
                         const MotionMap* motion, const Box* elsewhere) {
    windowsScored_ = 0;
    colourless_ = false;
    blobBoxes_.clear();
    kept_.clear();
    if (frame.y.empty() || frame.u.empty() || frame.v.empty() || out.empty()) return 0;
    maskStep_ = std::max(1, (frame.u.width() + params_.maskMaxWidth - 1) / params_.maskMaxWidth);
    skin_.probabilityMap(frame, maskStep_, prob_);
    if (prob_.empty()) return 0;
    buildMask();
    maskCellPx_ = 2 * maskStep_;
    findBlobs();
    // A colourless frame has no skin: where the video moves takes the skin blobs' place, and
    // without motion (a still, or a visitor holding still) the whole frame is scanned.
    const bool colourless =
        blobBoxes_.empty() && params_.grayFallback != 0 && verifier != nullptr && achromatic(frame);
    colourless_ = colourless;
    const bool grey = colourless && !(motion != nullptr && useMotion(*motion));
    if (elsewhere != nullptr) {
        // The blobs of the face already known (its centre inside, or inside it) are not
        // searched again, and the whole-frame scan would find it again.
        if (grey) return 0;
        auto inside = [](const Box& b, int x, int y) {
            return x >= b.x && x < b.x + b.w && y >= b.y && y < b.y + b.h;
        };
        const Box& f = *elsewhere;
        std::erase_if(blobBoxes_, [&](const Box& b) {
            return inside(b, f.x + f.w / 2, f.y + f.h / 2) ||
                   inside(f, b.x + b.w / 2, b.y + b.h / 2);
        });
    }
    if (blobBoxes_.empty() && !grey) return 0;
    prepareLuma(frame);
    const float ls = static_cast<float>(lumaScale_);
    const float minW = static_cast<float>(params_.minFaceWidth) / ls;
    if (grey) {
        searchBlob(BoxF{0, 0, static_cast<float>(integral_.width()),
                        static_cast<float>(integral_.height())},
                   minW, std::max(1, params_.grayMaxWindows), true);
        verifyGrey(frame.y, *verifier);
        growGrey(frame.y, *verifier, minW);
    }
    for (const Box& fb : blobBoxes_)
        searchBlob(BoxF{fb.x / ls, fb.y / ls, fb.w / ls, fb.h / ls}, minW,
                   std::max(1, params_.maxWindowsPerBlob), false);

    // Across blobs (the windows of neighbouring blobs may overlap), best first. The faces a
    // grey scan verified are all faces by their landmarks, and the eigenfaces do not rank
    // them (see grayFallback): the nearest visitor, the widest, comes first, as a takeover
    // would decide a second later.
    if (grey)
        sortWidestFirst();
    else
        std::sort(kept_.begin(), kept_.end(),
                  [](const Candidate& a, const Candidate& c) { return a.score > c.score; });
    candidates_.clear();
    for (const Candidate& c : kept_) {
        bool suppressed = false;
        for (const Candidate& k : candidates_) suppressed = suppressed || overlaps(c.box, k.box);
        if (!suppressed) candidates_.push_back(c);
    }
    kept_.swap(candidates_);
    const int n = static_cast<int>(std::min(kept_.size(), out.size()));
    for (int i = 0; i < n; ++i) {
        const BoxF& b = kept_[i].box;
        out[i].box =
            Box{static_cast<int>(std::lround(b.x * ls)), static_cast<int>(std::lround(b.y * ls)),
                static_cast<int>(std::lround(b.w * ls)), static_cast<int>(std::lround(b.h * ls))};
        out[i].score = kept_[i].score;
    }
    return n;
}

std::optional<Detection> FaceDetector::detectBest(const YuvView& frame, LandmarkDetector* verifier,
                                                  const MotionMap* motion) {
    Detection d;
    if (detect(frame, std::span<Detection>(&d, 1), verifier, motion) == 0) return std::nullopt;
    return d;
}

EigenScore FaceDetector::verify(const YuvView& frame, const Box& box) {
    prepareLuma(frame);
    const float ls = static_cast<float>(lumaScale_);
    const BoxF b{box.x / ls, box.y / ls, box.w / ls, box.h / ls};
    samplePatch(integral_, eigen_.innerOf(b), eigen_.size(), patch_);
    EigenScore s;
    if (eigen_.prepare(patch_) <= 0) return s;
    return eigen_.score(patch_, params_.eigenCount, weights_);
}

}  // namespace am::vision
