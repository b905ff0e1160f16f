#include "vision/skin_labels.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace am::vision {
namespace {

using Pt = std::array<float, 2>;

bool readText(const std::string& path, std::string& out) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return false;
    std::ostringstream ss;
    ss << f.rdbuf();
    out = ss.str();
    return true;
}

// The value of attribute `name` in an element's attributes: the first place where
// name\s*=\s* is followed by a value in single or double quotes (what the regular expression
// name\s*=\s*'([^']*)'|name\s*=\s*"([^"]*)" finds, as a plain scan: compiling that
// expression for each of the ~3,800 attributes of the training XML took 4-5 s of every test
// process that loads it under ASan).
std::string attr(const std::string& tag, const std::string& name) {
    const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
    for (size_t at = tag.find(name); at != std::string::npos; at = tag.find(name, at + 1)) {
        size_t i = at + name.size();
        while (i < tag.size() && space(tag[i])) ++i;
        if (i >= tag.size() || tag[i] != '=') continue;
        ++i;
        while (i < tag.size() && space(tag[i])) ++i;
        if (i >= tag.size() || (tag[i] != '\'' && tag[i] != '"')) continue;
        const size_t end = tag.find(tag[i], i + 1);
        if (end == std::string::npos) continue;
        return tag.substr(i + 1, end - i - 1);
    }
    return {};
}

// The next <name ...> element of `text` from `pos`: its attributes and its body (empty for
// <name .../>). A plain scan: std::regex recurses per character and overflows the stack
// on a long body.
bool nextElement(const std::string& text, size_t& pos, const std::string& name, std::string& attrs,
                 std::string& body) {
    const std::string open = "<" + name, close = "</" + name + ">";
    for (;;) {
        const size_t start = text.find(open, pos);
        if (start == std::string::npos) return false;
        const size_t after = start + open.size();
        if (after < text.size() && !std::isspace(static_cast<unsigned char>(text[after])) &&
            text[after] != '>' && text[after] != '/') {
            pos = after;  // a longer tag name (<images> for <image>)
            continue;
        }
        const size_t end = text.find('>', after);
        if (end == std::string::npos) return false;
        const bool selfClosing = end > after && text[end - 1] == '/';
        attrs = text.substr(after, (selfClosing ? end - 1 : end) - after);
        if (selfClosing) {
            body.clear();
            pos = end + 1;
            return true;
        }
        const size_t finish = text.find(close, end + 1);
        if (finish == std::string::npos) return false;
        body = text.substr(end + 1, finish - end - 1);
        pos = finish + close.size();
        return true;
    }
}

bool inside(const std::vector<Pt>& poly, float x, float y) {
    bool in = false;
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
        const Pt& a = poly[i];
        const Pt& b = poly[j];
        if ((a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0])
            in = !in;
    }
    return in;
}

std::vector<Pt> scaled(const std::vector<Pt>& poly, float s) {
    Pt c{0, 0};
    for (const Pt& p : poly) {
        c[0] += p[0];
        c[1] += p[1];
    }
    c[0] /= static_cast<float>(poly.size());
    c[1] /= static_cast<float>(poly.size());
    std::vector<Pt> out;
    for (const Pt& p : poly) out.push_back({c[0] + s * (p[0] - c[0]), c[1] + s * (p[1] - c[1])});
    return out;
}

}  // namespace

Box LabelledFace::landmarkBox() const {
    if (points.empty()) return labelledBox;
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (const Pt& p : points) {
        x0 = std::min(x0, p[0]);
        y0 = std::min(y0, p[1]);
        x1 = std::max(x1, p[0]);
        y1 = std::max(y1, p[1]);
    }
    return Box{static_cast<int>(std::lround(x0)), static_cast<int>(std::lround(y0)),
               static_cast<int>(std::lround(x1 - x0)), static_cast<int>(std::lround(y1 - y0))};
}

Result<std::vector<LabelledImage>> loadDlibXml(const std::string& xmlPath) {
    std::string text;
    if (!readText(xmlPath, text)) return fail(xmlPath + ": cannot open");
    const std::filesystem::path dir = std::filesystem::path(xmlPath).parent_path();
    std::vector<LabelledImage> images;
    std::string imageAttrs, body, head, parts, partAttrs, unused;
    for (size_t at = 0; nextElement(text, at, "image", imageAttrs, body);) {
        LabelledImage img;
        img.path = (dir / attr(imageAttrs, "file")).string();
        for (size_t b = 0; nextElement(body, b, "box", head, parts);) {
            LabelledFace face;
            face.labelledBox = Box{
                std::atoi(attr(head, "left").c_str()), std::atoi(attr(head, "top").c_str()),
                std::atoi(attr(head, "width").c_str()), std::atoi(attr(head, "height").c_str())};
            std::vector<Pt> pts(68, Pt{0, 0});
            int found = 0;
            for (size_t p = 0; nextElement(parts, p, "part", partAttrs, unused);) {
                const int idx = std::atoi(attr(partAttrs, "name").c_str());
                if (idx < 0 || idx >= 68) continue;
                pts[idx] = {static_cast<float>(std::atof(attr(partAttrs, "x").c_str())),
                            static_cast<float>(std::atof(attr(partAttrs, "y").c_str()))};
                ++found;
            }
            if (found == 68) face.points = std::move(pts);
            img.faces.push_back(std::move(face));
        }
        images.push_back(std::move(img));
    }
    if (images.empty()) return fail(xmlPath + ": no <image> entries");
    return images;
}

Result<LabelledImage> loadPts(const std::string& ptsPath) {
    std::string text;
    if (!readText(ptsPath, text)) return fail(ptsPath + ": cannot open");
    const size_t open = text.find('{'), close = text.find('}');
    if (open == std::string::npos || close == std::string::npos || close < open)
        return fail(ptsPath + ": not an IBUG .pts file (no { ... } block)");
    std::istringstream ss(text.substr(open + 1, close - open - 1));
    LabelledFace face;
    float x = 0, y = 0;
    while (ss >> x >> y) face.points.push_back({x, y});
    if (face.points.size() != 68)
        return fail(ptsPath + ": expected 68 points, found " + std::to_string(face.points.size()));
    face.labelledBox = face.landmarkBox();
    LabelledImage img;
    std::filesystem::path p(ptsPath);
    for (const char* ext : {".jpg", ".png", ".jpeg"}) {
        std::filesystem::path c = p;
        c.replace_extension(ext);
        if (std::filesystem::exists(c)) {
            img.path = c.string();
            break;
        }
    }
    if (img.path.empty()) return fail(ptsPath + ": no .jpg or .png image next to it");
    img.faces.push_back(std::move(face));
    return img;
}

Result<std::vector<LabelledImage>> loadLabels(const std::string& path) {
    const std::string ext = std::filesystem::path(path).extension().string();
    if (ext == ".xml") return loadDlibXml(path);
    if (ext == ".pts") {
        auto one = loadPts(path);
        if (!one) return fail(one.error());
        return std::vector<LabelledImage>{std::move(*one)};
    }
    return fail(path + ": unknown label format (expected .xml or .pts)");
}

void rasteriseSkin(const LabelledFace& face, float scale, GrayImage& mask) {
    if (face.points.size() != 68) return;
    auto range = [&](int a, int b) {
        std::vector<Pt> out;
        for (int i = a; i <= b; ++i)
            out.push_back({face.points[i][0] / scale, face.points[i][1] / scale});
        return out;
    };
    // Hull: jaw 0..16, then the brows back from 26 to 17.
    std::vector<Pt> hull = range(0, 16);
    for (int i = 26; i >= 17; --i)
        hull.push_back({face.points[i][0] / scale, face.points[i][1] / scale});
    hull = scaled(hull, 0.85f);
    const std::vector<Pt> rEye = scaled(range(36, 41), 1.8f), lEye = scaled(range(42, 47), 1.8f);
    const std::vector<Pt> mouth = scaled(range(48, 59), 1.25f);
    // Brows as bands: each brow line and the same line moved down to the eyes' top.
    std::vector<Pt> rBrow = range(17, 21), lBrow = range(22, 26);
    for (int i = 21; i >= 17; --i)
        rBrow.push_back({face.points[i][0] / scale,
                         face.points[i][1] / scale + 0.08f * face.landmarkBox().h / scale});
    for (int i = 26; i >= 22; --i)
        lBrow.push_back({face.points[i][0] / scale,
                         face.points[i][1] / scale + 0.08f * face.landmarkBox().h / scale});
    rBrow = scaled(rBrow, 1.3f);
    lBrow = scaled(lBrow, 1.3f);
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (const Pt& p : hull) {
        x0 = std::min(x0, p[0]);
        y0 = std::min(y0, p[1]);
        x1 = std::max(x1, p[0]);
        y1 = std::max(y1, p[1]);
    }
    const int ix0 = std::max(0, static_cast<int>(x0)), iy0 = std::max(0, static_cast<int>(y0));
    const int ix1 = std::min(mask.width() - 1, static_cast<int>(x1) + 1);
    const int iy1 = std::min(mask.height() - 1, static_cast<int>(y1) + 1);
    for (int y = iy0; y <= iy1; ++y)
        for (int x = ix0; x <= ix1; ++x) {
            const float px = static_cast<float>(x) + 0.5f, py = static_cast<float>(y) + 0.5f;
            if (!inside(hull, px, py)) continue;
            if (inside(rEye, px, py) || inside(lEye, px, py) || inside(mouth, px, py) ||
                inside(rBrow, px, py) || inside(lBrow, px, py))
                continue;
            mask(x, y) = 255;
        }
}

}  // namespace am::vision
