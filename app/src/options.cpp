#include "app/options.h"

#include <charconv>
#include <string_view>

namespace am::app {

const char* usageText() {
    return "usage: avatar-mirror [--config FILE] [--camera URI] [--display URI] [--button URI]\n"
           "                     [--frames N] [--track-csv FILE] [--truth-csv FILE]\n"
           "                     [--print-config] [--status]\n"
           "\n"
           "  --config FILE     configuration (default: " AM_INSTALL_CONFIG
           " if present, else built-in)\n"
           "  --camera URI      libcamera[:ID] | v4l2:/dev/videoN | file:PATH[?faults] |\n"
           "                    synthetic:SCENARIO.toml\n"
           "  --display URI     kms[:CONNECTOR] | headless:DIR | none\n"
           "  --button URI      gpiod:CHIP:LINE | script:F1,F2,... | none\n"
           "  --frames N        stop after N processed frames\n"
           "  --track-csv FILE  write one row of tracking results per processed frame\n"
           "  --truth-csv FILE  synthetic camera: write the exact pose and feature points of\n"
           "                    each delivered frame, in the --track-csv columns\n"
           "  --print-config    print the effective configuration and exit\n"
           "  --status          print the running mirror's status file ([log] status of the\n"
           "                    configuration) and exit: 1 when missing or stale\n"
           "  --help, --version\n"
           "\n"
           "SIGHUP reloads the configuration file; SIGINT and SIGTERM stop.\n";
}

Result<Options> parseOptions(int argc, const char* const* argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        std::string_view arg = argv[i];
        std::string_view value;
        bool inlineValue = false;
        if (const size_t eq = arg.find('=');
            arg.rfind("--", 0) == 0 && eq != std::string_view::npos) {
            value = arg.substr(eq + 1);
            arg = arg.substr(0, eq);
            inlineValue = true;
        }
        auto takeValue = [&]() -> Result<std::string> {
            if (inlineValue) return std::string(value);
            if (i + 1 >= argc) return fail("option " + std::string(arg) + " needs a value");
            return std::string(argv[++i]);
        };
        auto setString = [&](std::optional<std::string>& target) -> Status {
            auto v = takeValue();
            if (!v) return Error{v.error()};
            if (v->empty()) return fail("option " + std::string(arg) + " needs a non-empty value");
            target = *v;
            return {};
        };
        Status s;
        if (arg == "--config")
            s = setString(o.configPath);
        else if (arg == "--camera")
            s = setString(o.camera);
        else if (arg == "--display")
            s = setString(o.display);
        else if (arg == "--button")
            s = setString(o.button);
        else if (arg == "--track-csv")
            s = setString(o.trackCsv);
        else if (arg == "--truth-csv")
            s = setString(o.truthCsv);
        else if (arg == "--frames") {
            auto v = takeValue();
            if (!v) return Error{v.error()};
            long n = 0;
            const auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
            if (ec != std::errc() || end != v->data() + v->size() || n <= 0)
                return fail("option --frames: '" + *v + "' is not a positive integer");
            o.frames = n;
        } else if (arg == "--print-config" && !inlineValue)
            o.printConfig = true;
        else if (arg == "--status" && !inlineValue)
            o.status = true;
        else if ((arg == "--help" || arg == "-h") && !inlineValue)
            o.help = true;
        else if (arg == "--version" && !inlineValue)
            o.version = true;
        else
            return fail("unknown option '" + std::string(argv[i]) + "' (see --help)");
        if (!s) return Error{s.error()};
    }
    return o;
}

}  // namespace am::app
