// avatar-tool eval TRACK.csv TRUTH.csv [--absolute] [--plot FILE.png]: how far a --track-csv
// is from a --truth-csv (the synthetic camera's, or a clip's). Prints "name value" lines
// (track_eval.h says what each figure pools); --plot draws yaw, pitch and roll of both against
// time.
#include <cstdio>
#include <string>

#include "command.h"
#include "core/image_io.h"
#include "track_eval.h"

namespace am::tool {
namespace {

int runEval(std::span<char*> args) {
    std::string trackPath, truthPath, plotPath;
    EvalMode mode = EvalMode::Relative;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        if (a == "--plot") {
            if (i + 1 >= args.size()) {
                std::fprintf(stderr, "avatar-tool eval: --plot needs a file name\n");
                return 2;
            }
            plotPath = args[++i];
        } else if (a == "--absolute") {
            mode = EvalMode::Absolute;
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "avatar-tool eval: unknown option '%s'\n", a.c_str());
            return 2;
        } else if (trackPath.empty()) {
            trackPath = a;
        } else if (truthPath.empty()) {
            truthPath = a;
        } else {
            std::fprintf(stderr, "avatar-tool eval: one TRACK.csv and one TRUTH.csv, not '%s'\n",
                         a.c_str());
            return 2;
        }
    }
    if (truthPath.empty()) {
        std::fprintf(
            stderr,
            "avatar-tool eval: usage: eval TRACK.csv TRUTH.csv [--absolute] [--plot FILE.png]\n");
        return 2;
    }
    auto track = readTrackCsv(trackPath);
    if (!track) {
        std::fprintf(stderr, "avatar-tool eval: %s\n", track.error().c_str());
        return 1;
    }
    auto truth = readTrackCsv(truthPath);
    if (!truth) {
        std::fprintf(stderr, "avatar-tool eval: %s\n", truth.error().c_str());
        return 1;
    }
    auto report = evaluate(*track, *truth, mode);
    if (!report) {
        std::fprintf(stderr, "avatar-tool eval: %s: %s\n", truthPath.c_str(),
                     report.error().c_str());
        return 1;
    }
    std::fputs(formatReport(*report).c_str(), stdout);
    if (!plotPath.empty())
        if (Status st = savePng(plotPath, plotReport(*report, 720, 180)); !st) {
            std::fprintf(stderr, "avatar-tool eval: %s\n", st.error().c_str());
            return 1;
        }
    return 0;
}

}  // namespace

AM_TOOL_COMMAND(eval, "eval TRACK.csv TRUTH.csv [--absolute] [--plot FILE.png]",
                "pose and feature-point error of a track against the truth (--absolute: no "
                "first-frame alignment)",
                runEval);

}  // namespace am::tool
