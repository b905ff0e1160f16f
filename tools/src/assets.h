// Where avatar-tool finds the shipped vision assets (skin_ht.bin, eigenfaces.bin,
// landmarks.bin): --assets DIR when given, else $AM_ASSET_DIR when set, else ./assets (a
// source tree), else the installed ones (AM_INSTALL_ASSETS_DIR, where the package puts them).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace am::tool {

inline std::string findAsset(const std::string& dir, const std::string& name) {
    // An explicit folder, --assets or $AM_ASSET_DIR, is used as given: a wrong one is named
    // in the error rather than passed over for another folder's assets.
    if (!dir.empty()) return dir + "/" + name;
    if (const char* env = std::getenv("AM_ASSET_DIR"); env && *env)
        return std::string(env) + "/" + name;
    std::vector<std::string> dirs;
    dirs.emplace_back("assets");
    dirs.emplace_back(AM_INSTALL_ASSETS_DIR);
    for (const std::string& d : dirs)
        if (std::filesystem::exists(d + "/" + name)) return d + "/" + name;
    return dirs.front() + "/" + name;  // named in the error when nothing is found
}

}  // namespace am::tool
