#include "synthetic/scenario.h"

// Debian's toml++ is a shared library built with exceptions; its parse_error is caught
// here and becomes an error value, so nothing is thrown out of this file.
#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/input_file.h"

namespace am::hal {
namespace {

std::string where(const std::string& source, const toml::node& node) {
    const auto& src = node.source();
    if (!src.begin) return source;
    return source + ":" + std::to_string(src.begin.line);
}

std::string oneLine(std::string_view text) {
    std::string out;
    for (const char c : text) out += (c == '\n' || c == '\r') ? ' ' : c;
    return out;
}

std::string number(double v) {
    std::ostringstream out;
    out << v;
    return out.str();
}

// A number in [min, max] (integers accepted), or an error naming the key and where.
Status readNumber(const toml::node& node, const std::string& source, std::string_view key,
                  double min, double max, double& out) {
    const std::string at = where(source, node) + ": key '" + std::string(key) + "'";
    if (!node.is_number()) return fail(at + ": expected a number");
    const double v =
        node.is_integer() ? static_cast<double>(*node.value<int64_t>()) : *node.value<double>();
    if (!std::isfinite(v) || v < min || v > max)
        return fail(at + " = " + number(v) + " is out of range [" + number(min) + ", " +
                    number(max) + "]");
    out = v;
    return {};
}

struct KeyField {
    const char* name;
    double min, max;
    double ScenarioState::*member;
};

constexpr KeyField kKeyFields[] = {
    {"yaw_deg", -180, 180, &ScenarioState::yawDeg},
    {"pitch_deg", -180, 180, &ScenarioState::pitchDeg},
    {"roll_deg", -180, 180, &ScenarioState::rollDeg},
    {"tx_mm", -5000, 5000, &ScenarioState::txMm},
    {"ty_mm", -5000, 5000, &ScenarioState::tyMm},
    {"tz_mm", 50, 10000, &ScenarioState::tzMm},
    {"mouth_open", 0, 1, &ScenarioState::mouthOpen},
    {"smile", 0, 1, &ScenarioState::smile},
    {"brows_up", 0, 1, &ScenarioState::browsUp},
    {"eyes_closed", 0, 1, &ScenarioState::eyesClosed},
    {"light", 0, 4, &ScenarioState::light},
};

// A [[NAME]] list of keys (`name` is "key" or "visitor.key") into `keys`.
Status parseKeys(const toml::node& node, const std::string& source, const char* name,
                 std::vector<ScenarioKey>& keys) {
    const toml::array* array = node.as_array();
    if (!array || !array->is_array_of_tables())
        return fail(where(source, node) + ": key '" + name + "': expected [[" + name + "]] tables");
    ScenarioState prev;
    for (const toml::node& item : *array) {
        const toml::table& t = *item.as_table();
        ScenarioKey sk;
        sk.state = prev;
        bool haveT = false;
        for (const auto& [fk, fnode] : t) {
            const std::string fname(fk.str());
            Status fs;
            if (fname == "t_s") {
                fs = readNumber(fnode, source, "t_s", 0, 86400, sk.tS);
                haveT = true;
            } else {
                const KeyField* field = nullptr;
                for (const KeyField& f : kKeyFields)
                    if (fname == f.name) field = &f;
                if (!field)
                    return fail(where(source, fnode) + ": key '" + fname + "': unknown in [[" +
                                name +
                                "]] (expected t_s, yaw_deg, pitch_deg, "
                                "roll_deg, tx_mm, ty_mm, tz_mm, mouth_open, smile, "
                                "brows_up, eyes_closed, light)");
                fs = readNumber(fnode, source, fname, field->min, field->max,
                                sk.state.*field->member);
            }
            if (!fs) return Error{fs.error()};
        }
        if (!haveT) return fail(where(source, item) + ": key 't_s': missing in [[" + name + "]]");
        if (!keys.empty() && sk.tS <= keys.back().tS)
            return fail(where(source, item) + ": key 't_s' = " + number(sk.tS) +
                        ": keys must be in increasing time (previous " + number(keys.back().tS) +
                        ")");
        keys.push_back(sk);
        prev = sk.state;
    }
    return {};
}

// A string key's value (a path), or an error naming it.
Status readPath(const toml::node& node, const std::string& at, std::string& out) {
    if (!node.is_string()) return fail(at + ": expected a string (a path)");
    out = *node.value<std::string>();
    if (out.empty()) return fail(at + ": empty path");
    return {};
}

// The [[visitor]] list: each a texture, its landmarks and at least two [[visitor.key]].
Status parseVisitors(const toml::node& node, const std::string& source,
                     std::vector<ScenarioVisitor>& visitors) {
    const toml::array* array = node.as_array();
    if (!array || !array->is_array_of_tables())
        return fail(where(source, node) + ": key 'visitor': expected [[visitor]] tables");
    for (const toml::node& item : *array) {
        ScenarioVisitor v;
        for (const auto& [k, vnode] : *item.as_table()) {
            const std::string key(k.str());
            const std::string at = where(source, vnode) + ": key '" + key + "'";
            Status s;
            if (key == "texture")
                s = readPath(vnode, at, v.texture), v.textureAt = where(source, vnode);
            else if (key == "landmarks")
                s = readPath(vnode, at, v.landmarks), v.landmarksAt = where(source, vnode);
            else if (key == "key")
                s = parseKeys(vnode, source, "visitor.key", v.keys);
            else
                return fail(at + ": unknown in [[visitor]] (expected texture, landmarks, " +
                            "[[visitor.key]])");
            if (!s) return s;
        }
        const std::string at = where(source, item);
        if (v.texture.empty()) return fail(at + ": key 'texture': missing in [[visitor]]");
        if (v.landmarks.empty()) return fail(at + ": key 'landmarks': missing in [[visitor]]");
        if (v.keys.size() < 2)
            return fail(at + ": key 'visitor.key': at least two [[visitor.key]] entries");
        visitors.push_back(std::move(v));
    }
    return {};
}

}  // namespace

long Scenario::frameCount() const {
    return static_cast<long>(std::floor(durationS() * fps + 1e-9));
}

ScenarioState interpolate(const std::vector<ScenarioKey>& keys, double tS) {
    if (keys.empty()) return {};
    if (tS <= keys.front().tS) return keys.front().state;
    if (tS >= keys.back().tS) return keys.back().state;
    size_t k = 1;
    while (keys[k].tS < tS) ++k;
    const ScenarioKey& a = keys[k - 1];
    const ScenarioKey& b = keys[k];
    const double w = (tS - a.tS) / (b.tS - a.tS);
    ScenarioState s;
    for (const KeyField& f : kKeyFields)
        s.*f.member = (1 - w) * a.state.*f.member + w * b.state.*f.member;
    return s;
}

Result<Scenario> parseScenario(const std::string& text, const std::string& source) {
    toml::table root;
    try {
        root = toml::parse(text, source);
    } catch (const toml::parse_error& err) {
        return fail(source + ":" + std::to_string(err.source().begin.line) + ": " +
                    oneLine(err.description()));
    }
    Scenario sc;
    sc.path = source;
    bool haveKeys = false;
    bool seen[6] = {};  // texture landmarks width height fps focal_px
    for (const auto& [k, node] : root) {
        const std::string key(k.str());
        const std::string at = where(source, node) + ": key '" + key + "'";
        const toml::node& value = node;
        auto str = [&](std::string& out) { return readPath(value, at, out); };
        Status s;
        double v = 0;
        if (key == "texture")
            s = str(sc.texture), seen[0] = true, sc.textureAt = where(source, node);
        else if (key == "landmarks")
            s = str(sc.landmarks), seen[1] = true, sc.landmarksAt = where(source, node);
        else if (key == "width" || key == "height") {
            if (!node.is_integer()) return fail(at + ": expected an integer");
            s = readNumber(node, source, key, 16, 4096, v);
            if (s && static_cast<long>(v) % 2 != 0)
                return fail(at + " = " + number(v) + " must be even (I420)");
            (key == "width" ? sc.width : sc.height) = static_cast<int>(v);
            seen[key == "width" ? 2 : 3] = true;
        } else if (key == "fps")
            s = readNumber(node, source, key, 1, 240, sc.fps), seen[4] = true;
        else if (key == "focal_px")
            s = readNumber(node, source, key, 10, 100000, sc.focalPx), seen[5] = true;
        else if (key == "key") {
            s = parseKeys(node, source, "key", sc.keys);
            haveKeys = true;
        } else if (key == "visitor") {
            s = parseVisitors(node, source, sc.visitors);
        } else {
            return fail(at + ": unknown (expected texture, landmarks, width, height, fps, " +
                        "focal_px, [[key]], [[visitor]])");
        }
        if (!s) return Error{s.error()};
    }
    const char* names[6] = {"texture", "landmarks", "width", "height", "fps", "focal_px"};
    for (int i = 0; i < 6; ++i)
        if (!seen[i]) return fail(source + ": key '" + names[i] + "': missing");
    if (!haveKeys || sc.keys.size() < 2 || sc.durationS() <= 0)
        return fail(source + ": key 'key': at least two [[key]] entries, the last at t_s > 0");
    if (sc.frameCount() < 1)
        return fail(where(source, *root.get("key")) +
                    ": key 't_s': the clip is shorter than one frame");
    const std::filesystem::path dir = std::filesystem::path(source).parent_path();
    auto resolve = [&](std::string& p) {
        if (!p.empty() && p[0] != '/') p = (dir / p).lexically_normal().string();
    };
    resolve(sc.texture);
    resolve(sc.landmarks);
    for (ScenarioVisitor& v : sc.visitors) {
        resolve(v.texture);
        resolve(v.landmarks);
    }
    return sc;
}

Result<Scenario> loadScenario(const std::string& path) {
    constexpr size_t kMaxScenarioBytes = 1 << 20;  // a scenario is a few KiB of keys
    auto text = readRegularFile(path, kMaxScenarioBytes);
    if (!text) return Error{text.error()};
    auto sc = parseScenario(*text, path);
    if (!sc) return sc;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(sc->texture, ec))
        return fail(sc->textureAt + ": key 'texture': no such file " + sc->texture);
    if (!std::filesystem::is_regular_file(sc->landmarks, ec))
        return fail(sc->landmarksAt + ": key 'landmarks': no such file " + sc->landmarks);
    for (const ScenarioVisitor& v : sc->visitors) {
        if (!std::filesystem::is_regular_file(v.texture, ec))
            return fail(v.textureAt + ": key 'texture': no such file " + v.texture);
        if (!std::filesystem::is_regular_file(v.landmarks, ec))
            return fail(v.landmarksAt + ": key 'landmarks': no such file " + v.landmarks);
    }
    return sc;
}

}  // namespace am::hal
