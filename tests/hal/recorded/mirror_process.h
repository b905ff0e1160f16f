// Runs the avatar-mirror executable for the hardware-absent tests: its exit status and
// its stderr, to check that a missing device ends the process with one line and a
// non-zero exit. Skips when the executable has not been built (test_hal does not depend
// on it).
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace am::hal::proc {

struct MirrorRun {
    int exitCode = -1;
    std::string output;  // stderr and stdout
};

inline bool mirrorBuilt() {
    struct stat st {};
    return stat(AM_MIRROR_EXE, &st) == 0;
}

inline MirrorRun runMirror(const std::string& args) {
    MirrorRun run;
    const std::string command = std::string(AM_MIRROR_EXE) + " " + args + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return run;
    char buf[512];
    while (size_t n = fread(buf, 1, sizeof buf, pipe)) run.output.append(buf, n);
    const int status = pclose(pipe);
    run.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return run;
}

// The lines the process printed that are not libcamera's own log (it may warn on hosts
// without its IPA modules).
inline std::string ownLines(const std::string& output) {
    std::string out;
    size_t start = 0;
    while (start < output.size()) {
        size_t end = output.find('\n', start);
        if (end == std::string::npos) end = output.size();
        const std::string line = output.substr(start, end - start);
        if (line.rfind("avatar-mirror:", 0) == 0) out += line + "\n";
        start = end + 1;
    }
    return out;
}

// A clip to stand in for the camera while another device's absence is tested.
inline std::string clipCamera() {
    return std::string("file:") + AM_TEST_DATA_DIR + "/bu_ssm9/ssm9.mpg";
}

}  // namespace am::hal::proc
