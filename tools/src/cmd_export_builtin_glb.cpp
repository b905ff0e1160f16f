// avatar-tool export-builtin-glb: writes the built-in head (tools/builtin/builtin_head_glb.h)
// as a .glb, the source of assets/avatars/builtin.glb.
#include <cstdio>
#include <fstream>
#include <string>

#include "builtin_head_glb.h"
#include "command.h"

namespace am::tool {
namespace {

constexpr const char* kName = "avatar-tool export-builtin-glb";

int runExportBuiltinGlb(std::span<char*> args) {
    std::string assets = std::string(AM_INSTALL_ASSETS_DIR) + "/avatar", out;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        if ((a == "--assets" || a == "--out") && i + 1 < args.size()) {
            (a == "--out" ? out : assets) = args[++i];
        } else {
            std::fprintf(stderr, "%s: unexpected argument %s\n", kName, a.c_str());
            return 2;
        }
    }
    if (out.empty()) {
        std::fprintf(stderr, "usage: %s [--assets DIR] --out FILE.glb\n", kName);
        return 2;
    }
    auto glb = builtinHeadGlb(assets);
    if (!glb) {
        std::fprintf(stderr, "%s: %s\n", kName, glb.error().c_str());
        return 1;
    }
    std::ofstream f(out, std::ios::binary);
    f.write(glb->data(), static_cast<std::streamsize>(glb->size()));
    if (!f.flush()) {
        std::fprintf(stderr, "%s: %s: cannot write\n", kName, out.c_str());
        return 1;
    }
    std::printf("%s: %zu bytes\n", out.c_str(), glb->size());
    return 0;
}

// Registered by hand: AM_TOOL_COMMAND cannot name a command with a '-'.
[[maybe_unused]] const bool registeredExportBuiltinGlb = registerCommand(
    {"export-builtin-glb", "export-builtin-glb [--assets DIR] --out FILE.glb",
     "write the built-in head as glTF (the source of avatars/builtin.glb)", runExportBuiltinGlb});

}  // namespace
}  // namespace am::tool
