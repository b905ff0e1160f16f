// avatar-tool: offline tools of the avatar mirror. See `avatar-tool --help`.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "command.h"
#include "core/standard_fds.h"

namespace am::tool {
namespace {

std::vector<Command>& table() {
    static std::vector<Command> commands;
    return commands;
}

void usage(FILE* out) {
    std::fprintf(out, "usage: avatar-tool COMMAND [ARGS...]\n\ncommands:\n");
    auto commands = table();
    std::sort(commands.begin(), commands.end(),
              [](const Command& a, const Command& b) { return a.name < b.name; });
    for (const Command& c : commands)
        std::fprintf(out, "  %-44.*s %.*s\n", static_cast<int>(c.usage.size()), c.usage.data(),
                     static_cast<int>(c.summary.size()), c.summary.data());
}

}  // namespace

bool registerCommand(const Command& command) {
    table().push_back(command);
    return true;
}

}  // namespace am::tool

int main(int argc, char** argv) {
    using namespace am::tool;
    if (!am::openStandardDescriptors()) return 1;
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const std::string name = argv[1];
    if (name == "--help" || name == "-h" || name == "help") {
        usage(stdout);
        return 0;
    }
    for (const Command& c : table())
        if (c.name == name) {
            const int code = c.run(std::span<char*>(argv + 2, argv + argc));
            // What was printed reached stdout: a full disk or a closed pipe is a failure.
            if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
                std::fprintf(stderr, "avatar-tool %s: stdout: write failed: %s\n", name.c_str(),
                             std::strerror(errno));
                return code == 0 ? 1 : code;
            }
            return code;
        }
    std::fprintf(stderr, "avatar-tool: unknown command '%s' (see avatar-tool --help)\n",
                 name.c_str());
    return 2;
}
