// Device URIs and the scripted button's frame list on arbitrary text.
#include <cstdlib>
#include <string>

#include "fuzz.h"
#include "hal/button.h"
#include "hal/uri.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace am::hal;
    const std::string text(reinterpret_cast<const char*>(data), size);
    auto uri = Uri::parse(text);
    if (uri) {
        (void)uri->intParam("stall_at", -1, 0, 1000);
        (void)uri->boolParam("loop", false);
        (void)uri->onlyParams({"pace", "loop"});
    }
    auto button = openButton("script:" + text, ButtonConfig{});
    if (button) {
        ButtonEvent event;
        for (uint64_t f = 0; f < 64; ++f) (void)(*button)->poll(event, f * 1000, 0);
    }
    return 0;
}
