// The TOML configuration loader on arbitrary text: an error or a configuration, never a
// crash; and an accepted configuration prints back to text that loads to the same.
#include <cstdlib>
#include <string>

#include "app/config.h"
#include "fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    am::app::Config config;
    const am::Status s = am::app::parseConfig(text, "fuzz.toml", config);
    if (!s) {
        if (s.error().empty() || s.error().find('\n') != std::string::npos) std::abort();
        return 0;
    }
    const std::string printed = am::app::printConfig(config);
    am::app::Config again;
    if (!am::app::parseConfig(printed, "printed.toml", again) ||
        am::app::printConfig(again) != printed)
        std::abort();
    return 0;
}
