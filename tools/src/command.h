// avatar-tool sub-commands register themselves here, one source file each:
//
//   static int runDetect(std::span<char*> args);
//   AM_TOOL_COMMAND(detect, "detect IMAGE...", "print file,x,y,w,h,score per face", runDetect);
//
// args holds the arguments after the sub-command's name. A command returns the process
// exit code: 0 on success, 1 on a runtime failure, 2 on bad usage; it prints errors as one
// line on stderr, "avatar-tool NAME: what: why".
#pragma once

#include <span>
#include <string_view>

namespace am::tool {

using CommandFn = int (*)(std::span<char*> args);

struct Command {
    std::string_view name;
    std::string_view usage;
    std::string_view summary;
    CommandFn run;
};

// Adds a command to the table that main() dispatches on; returns true so it can seed a
// static initialiser.
bool registerCommand(const Command& command);

}  // namespace am::tool

#define AM_TOOL_COMMAND(ident, usage, summary, fn) \
    static const bool amToolRegistered_##ident =   \
        ::am::tool::registerCommand({#ident, usage, summary, fn})
