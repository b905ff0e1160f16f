#include "app/config.h"

// Debian's toml++ is a shared library built with exceptions; its parse_error is caught
// here and becomes an error value, so nothing is thrown out of this file.
#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <type_traits>

#include "core/input_file.h"

namespace am::app {

std::vector<ConfigField> configFields(Config& c) {
    const std::vector<std::string> levels = {"error", "warn", "info", "debug"};
    // One row a key, as the table reads best (clang-format would put every field on a line).
    // clang-format off
    return {
        {"camera", "uri", &c.camera.uri, 0, 0, {},
         "libcamera[:ID], v4l2:/dev/videoN, file:PATH[?faults] or synthetic:SCENARIO.toml"},
        {"camera", "width", &c.camera.device.width, 64, 4096, {}, "requested width (a clip has its own)"},
        {"camera", "height", &c.camera.device.height, 48, 4096, {}, "requested height"},
        {"camera", "fps", &c.camera.device.fps, 1, 120, {}, "requested frame rate"},
        {"camera", "buffers", &c.camera.device.bufferCount, 2, 16, {},
         "frame buffers in flight between camera, tracker and renderer"},
        {"camera", "timeout_ms", &c.camera.timeoutMs, 100, 60000, {},
         "no frame for this long is a stall: the camera is restarted"},
        {"camera", "restart_delay_ms", &c.camera.restartDelayMs, 0, 60000, {},
         "pause between attempts to reopen a lost camera"},
        {"display", "uri", &c.display.uri, 0, 0, {}, "kms[:CONNECTOR], headless:DIR or none"},
        {"display", "width", &c.display.device.width, 16, 4096, {}, "headless render width (KMS uses the mode)"},
        {"display", "height", &c.display.device.height, 16, 4096, {}, "headless render height"},
        {"display", "fps", &c.display.device.fps, 1, 240, {}, "headless: frame rate written in out.y4m"},
        {"display", "snapshot_every", &c.display.device.snapshotEvery, 0, 1000000, {},
         "headless: a PNG snapshot every N frames (0: none)"},
        {"display", "samples", &c.display.device.samples, 0, 16, {},
         "multisampling samples where offered (0: off)"},
        {"display", "inset", &c.display.inset, 0, 0, {}, "show the mirrored camera image beside the avatar"},
        {"display", "inset_scale", &c.display.insetScale, 0.1, 1.0, {}, "inset width as a share of the screen width"},
        {"button", "uri", &c.button.uri, 0, 0, {}, "gpiod:CHIP:LINE, script:F1,F2,... or none"},
        {"button", "debounce_ms", &c.button.device.debounceMs, 1, 500, {},
         "edges closer than this to the last accepted one are bounces"},
        {"button", "long_press_ms", &c.button.device.longPressMs, 200, 10000, {},
         "held this long: a long press (restarts the camera)"},
        {"tracker", "detect_every", &c.tracker.detectEvery, 1, 30, {},
         "in SEARCH, the face detector runs on every Nth frame"},
        {"tracker", "focal_px", &c.tracker.focalPx, 50, 10000, {}, "camera focal length in pixels"},
        {"tracker", "head_radius_mm", &c.tracker.headRadiusMm, 40, 150, {},
         "cylinder radius of the head model"},
        {"tracker", "eigen_count", &c.tracker.eigenCount, 1, 70, {},
         "eigenfaces used to verify a face candidate"},
        {"features", "smoothing", &c.features.smoothing, 0, 0, {},
         "smooth each feature point's displacement (One Euro filter)"},
        {"features", "min_cutoff_hz", &c.features.minCutoffHz, 0.01, 30, {},
         "smoothing cutoff of a still point: lower removes more jitter"},
        {"features", "beta", &c.features.beta, 0, 10, {},
         "cutoff rise per mm/s of a point's speed: higher lags less when it moves"},
        {"features", "d_cutoff_hz", &c.features.dCutoffHz, 0.01, 30, {},
         "cutoff of the speed estimate"},
        {"avatar", "scene", &c.avatar.scene, 0, 0, {"avatar", "camera"},
         "avatar, or camera (the mirrored camera image alone, e.g. to aim the camera)"},
        {"avatar", "skin", &c.avatar.skin, 0, 1, {}, "skin colour [r, g, b]"},
        {"avatar", "hair", &c.avatar.hair, 0, 1, {}, "hair colour [r, g, b]"},
        {"avatar", "eyes", &c.avatar.eyes, 0, 1, {}, "iris colour [r, g, b]"},
        {"avatar", "lips", &c.avatar.lips, 0, 1, {}, "lip colour [r, g, b]"},
        {"avatar", "background", &c.avatar.background, 0, 1, {}, "background colour [r, g, b]"},
        {"avatar", "mirror", &c.avatar.mirror, 0, 0, {}, "move as the visitor's mirror image"},
        {"avatar", "expression_gain", &c.avatar.expressionGain, 0, 3, {},
         "scales every feature's displacement"},
        {"avatar", "blink_interval_s", &c.avatar.blinkIntervalS, 0, 10, {},
         "idle: mean time between blinks (0: none)"},
        {"avatar", "breath_period_s", &c.avatar.breathPeriodS, 0, 10, {},
         "idle: breathing period (0: none)"},
        {"avatar", "model", &c.avatar.model, 0, 0, {},
         "prepared avatar file (avatar-tool prepare-avatar); empty: the built-in head"},
        {"log", "level", &c.log.level, 0, 0, levels, "error, warn, info or debug"},
        {"log", "stats_every_s", &c.log.statsEveryS, 0, 3600, {},
         "a line of per-stage timings every N seconds (0: never)"},
        {"log", "status", &c.log.status, 0, 0, {},
         "status file for technicians, replaced once a second (empty: none)"},
        {"assets", "dir", &c.assetsDir, 0, 0, {},
         "folder of the trained assets and the avatar (empty: the installed ones)"},
    };
    // clang-format on
}

namespace {

std::string typeName(const ConfigField& f) {
    struct {
        const char* operator()(std::string*) const { return "a string"; }
        const char* operator()(int*) const { return "an integer"; }
        const char* operator()(double*) const { return "a number"; }
        const char* operator()(bool*) const { return "a boolean"; }
        const char* operator()(Colour*) const { return "an array of 3 numbers [r, g, b]"; }
    } visitor;
    return std::visit(visitor, f.target);
}

std::string where(const std::string& source, const toml::node& node) {
    const auto& src = node.source();
    if (!src.begin) return source;
    return source + ":" + std::to_string(src.begin.line);
}

// toml++'s messages quote the offending text, which may hold a newline: keep one line.
std::string oneLine(std::string_view text) {
    std::string out;
    for (const char c : text) {
        if (c == '\n')
            out += "\\n";
        else if (c == '\r')
            out += "\\r";
        else if (static_cast<unsigned char>(c) < 0x20)
            out += '?';
        else
            out += c;
    }
    return out;
}

std::string formatNumber(double v) {
    std::ostringstream out;
    out << v;
    return out.str();
}

Status assign(const ConfigField& f, const toml::node& node, const std::string& source) {
    const std::string name = std::string(f.table) + "." + f.key;
    const std::string at = "config " + where(source, node) + ": " + name;
    auto rangeError = [&](const std::string& value) {
        return fail(at + " = " + value + " is out of range [" + formatNumber(f.min) + ", " +
                    formatNumber(f.max) + "]");
    };
    if (auto* s = std::get_if<std::string*>(&f.target)) {
        const auto v = node.value<std::string>();
        if (!node.is_string() || !v) return fail(at + ": expected " + typeName(f));
        if (!f.choices.empty()) {
            bool ok = false;
            for (const auto& choice : f.choices) ok = ok || choice == *v;
            std::string list;
            for (const auto& choice : f.choices) list += (list.empty() ? "" : ", ") + choice;
            if (!ok) return fail(at + " = \"" + *v + "\" is not one of: " + list);
        }
        **s = *v;
    } else if (auto* i = std::get_if<int*>(&f.target)) {
        const auto v = node.value<int64_t>();
        if (!node.is_integer() || !v) return fail(at + ": expected " + typeName(f));
        if (*v < f.min || *v > f.max) return rangeError(std::to_string(*v));
        **i = static_cast<int>(*v);
    } else if (auto* d = std::get_if<double*>(&f.target)) {
        if (!node.is_number()) return fail(at + ": expected " + typeName(f));
        const double v =
            node.is_integer() ? static_cast<double>(*node.value<int64_t>()) : *node.value<double>();
        if (!std::isfinite(v) || v < f.min || v > f.max) return rangeError(formatNumber(v));
        **d = v;
    } else if (auto* b = std::get_if<bool*>(&f.target)) {
        if (!node.is_boolean()) return fail(at + ": expected " + typeName(f));
        **b = *node.value<bool>();
    } else if (auto* colour = std::get_if<Colour*>(&f.target)) {
        const toml::array* array = node.as_array();
        if (!array || array->size() != 3) return fail(at + ": expected " + typeName(f));
        Colour value{};
        for (size_t k = 0; k < 3; ++k) {
            const toml::node& item = *array->get(k);
            if (!item.is_number()) return fail(at + ": expected " + typeName(f));
            value[k] = item.is_integer() ? static_cast<double>(*item.value<int64_t>())
                                         : *item.value<double>();
            if (!std::isfinite(value[k]) || value[k] < f.min || value[k] > f.max)
                return rangeError(formatNumber(value[k]));
        }
        **colour = value;
    }
    return {};
}

}  // namespace

Status parseConfig(std::string_view text, const std::string& source, Config& config) {
    toml::table root;
    try {
        root = toml::parse(text, source);
    } catch (const toml::parse_error& err) {
        return fail("config " + source + ":" + std::to_string(err.source().begin.line) + ": " +
                    oneLine(err.description()));
    }
    std::vector<ConfigField> fields = configFields(config);
    for (const auto& [tableKey, tableNode] : root) {
        const std::string tableName(tableKey.str());
        bool knownTable = false;
        for (const auto& f : fields) knownTable = knownTable || tableName == f.table;
        if (!knownTable)
            return fail("config " + where(source, tableNode) + ": unknown table or key '" +
                        tableName + "'");
        const toml::table* table = tableNode.as_table();
        if (!table)
            return fail("config " + where(source, tableNode) + ": '" + tableName +
                        "' must be a table ([" + tableName + "])");
        for (const auto& [key, node] : *table) {
            const ConfigField* field = nullptr;
            for (const auto& f : fields)
                if (tableName == f.table && key.str() == f.key) field = &f;
            if (!field)
                return fail("config " + where(source, node) + ": unknown key '" + tableName + "." +
                            std::string(key.str()) + "'");
            if (auto s = assign(*field, node, source); !s) return s;
        }
    }
    return {};
}

Status loadConfigFile(const std::string& path, Config& config) {
    // A configuration is a few KiB: a bound keeps /dev/zero or a stray large file from
    // being read into memory.
    constexpr size_t kMaxConfigBytes = 1 << 20;
    auto text = readRegularFile(path, kMaxConfigBytes);
    if (!text) return fail("config " + text.error());
    return parseConfig(*text, path, config);
}

std::vector<std::string> changedKeys(const Config& constA, const Config& constB) {
    Config a = constA, b = constB;  // configFields() wants mutable targets
    const std::vector<ConfigField> fa = configFields(a), fb = configFields(b);
    std::vector<std::string> changed;
    for (size_t i = 0; i < fa.size(); ++i) {
        const bool same = std::visit(
            [&](auto* x) {
                return *x == *std::get<std::remove_reference_t<decltype(x)>>(fb[i].target);
            },
            fa[i].target);
        if (!same) changed.push_back(std::string(fa[i].table) + "." + fa[i].key);
    }
    return changed;
}

// The shortest text that reads back to the same double, always with a decimal point.
static std::string printDouble(double v) {
    char buf[64];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
    std::string text(buf, ec == std::errc() ? end : buf);
    if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
    return text;
}

std::string printConfig(const Config& constConfig) {
    Config config = constConfig;  // configFields() wants mutable targets
    std::ostringstream out;
    const char* table = "";
    for (const ConfigField& f : configFields(config)) {
        if (std::string_view(table) != f.table) {
            out << (*table ? "\n" : "") << "[" << f.table << "]\n";
            table = f.table;
        }
        out << f.key << " = ";
        if (auto* s = std::get_if<std::string*>(&f.target)) out << toml::value<std::string>(**s);
        if (auto* i = std::get_if<int*>(&f.target)) out << **i;
        if (auto* d = std::get_if<double*>(&f.target)) out << printDouble(**d);
        if (auto* b = std::get_if<bool*>(&f.target)) out << (**b ? "true" : "false");
        if (auto* colour = std::get_if<Colour*>(&f.target))
            out << "[" << printDouble((**colour)[0]) << ", " << printDouble((**colour)[1]) << ", "
                << printDouble((**colour)[2]) << "]";
        out << "\n";
    }
    return out.str();
}

}  // namespace am::app

namespace am::app {

std::string resolveAssetsDir(const Config& config) {
    if (!config.assetsDir.empty()) return config.assetsDir;
    std::error_code ec;
    if (std::filesystem::exists(AM_INSTALL_ASSETS_DIR "/eigenfaces.bin", ec))
        return AM_INSTALL_ASSETS_DIR;
    return AM_SOURCE_ASSETS_DIR;
}

}  // namespace am::app
