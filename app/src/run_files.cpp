#include "app/run_files.h"

#include <sys/stat.h>

#include <filesystem>
#include <vector>

#include "hal/uri.h"

namespace am::app {
namespace {

struct RunFile {
    std::string role;  // "--track-csv", "the camera's clip", ...
    std::string path;
    bool output = false;
};

// One file: the same device and inode when both exist, else the same normalised path (a
// file that exists and one that does not are not the same).
bool sameFile(const std::string& a, const std::string& b) {
    struct stat sa {};
    struct stat sb {};
    const bool ea = ::stat(a.c_str(), &sa) == 0, eb = ::stat(b.c_str(), &sb) == 0;
    if (ea || eb) return ea && eb && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    std::error_code ec;
    const auto na = std::filesystem::weakly_canonical(std::filesystem::absolute(a, ec), ec);
    const auto nb = std::filesystem::weakly_canonical(std::filesystem::absolute(b, ec), ec);
    return na.lexically_normal() == nb.lexically_normal();
}

// The path of a file: or synthetic: camera URI, or of a headless: display, else empty.
std::string uriPath(const std::string& text, std::initializer_list<const char*> schemes) {
    auto uri = hal::Uri::parse(text);
    if (!uri) return {};
    for (const char* scheme : schemes)
        if (uri->scheme == scheme) return uri->path;
    return {};
}

}  // namespace

Status checkRunFiles(const Config& config, const std::string& configPath,
                     const std::string& trackCsv) {
    std::vector<RunFile> files;
    auto add = [&](std::string role, const std::string& path, bool output) {
        if (!path.empty()) files.push_back({std::move(role), path, output});
    };
    add("--config", configPath, false);
    const std::string clip = uriPath(config.camera.uri, {"file"});
    add("the camera's clip", clip, false);
    add("the camera's scenario", uriPath(config.camera.uri, {"synthetic"}), false);
    add("--track-csv", trackCsv, true);
    add("--truth-csv", config.camera.device.truthCsv, true);
    const std::string headless = uriPath(config.display.uri, {"headless"});
    add("the display's folder", headless, true);
    if (!headless.empty()) add("the display's out.y4m", headless + "/out.y4m", true);
    add("[log] status", config.log.status, true);
    for (size_t i = 0; i < files.size(); ++i)
        for (size_t j = 0; j < i; ++j) {
            const RunFile &out = files[i], &other = files[j];
            if (!out.output || !sameFile(out.path, other.path)) continue;
            return fail(out.role + " " + out.path + " is the same file as " + other.role + " " +
                        other.path +
                        (other.output ? ": two writers would mix their output in one file"
                                      : ": writing it would destroy an input"));
        }
    return {};
}

}  // namespace am::app
