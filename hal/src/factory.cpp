// Backend selection by URI scheme.
#include <string>

#include "backends.h"
#include "module_loader.h"

namespace am::hal {
namespace {

template <class T>
Result<std::unique_ptr<T>> notBuilt(const Uri& uri, const char* what, const char* option) {
    return fail(std::string(what) + " '" + uri.text + "': the " + uri.scheme +
                " backend was not built (configure with -D" + option +
                "=ON and its library installed)");
}

class NoDisplay final : public Display {
public:
    Status start() override { return {}; }
    void stop() override {}
    int width() const override { return 0; }
    int height() const override { return 0; }
    unsigned framebuffer() const override { return 0; }
    Status present() override { return {}; }
    bool drawable() const override { return false; }
};

class NoButton final : public Button {
public:
    Status start() override { return {}; }
    bool poll(ButtonEvent&, uint64_t, int64_t) override { return false; }
};

}  // namespace

std::string_view toString(CaptureStatus status) {
    switch (status) {
        case CaptureStatus::Ok:
            return "ok";
        case CaptureStatus::Timeout:
            return "timeout";
        case CaptureStatus::Starved:
            return "starved";
        case CaptureStatus::EndOfStream:
            return "end of stream";
        case CaptureStatus::Disconnected:
            return "disconnected";
        case CaptureStatus::Error:
            return "error";
    }
    return "?";
}

Result<std::unique_ptr<Camera>> openCamera(const std::string& text, const CameraConfig& config) {
    auto uri = Uri::parse(text);
    if (!uri) return Error{"camera: " + uri.error()};
    const std::string& s = uri->scheme;
    if (!config.truthCsv.empty() && s != "synthetic")
        return fail("--truth-csv " + config.truthCsv +
                    ": only the synthetic camera knows the truth (camera '" + text + "')");
    if (s == "file") return openFileCamera(*uri, config);
    if (s == "synthetic") {
#ifdef AM_HAVE_SYNTHETIC
        return openSyntheticCamera(*uri, config);
#else
        return notBuilt<Camera>(*uri, "camera", "AM_WITH_SYNTHETIC");
#endif
    }
    if (s == "libcamera") {
#ifdef AM_HAVE_LIBCAMERA
        return openModuleCamera("camera-libcamera", *uri, config);  // no exe links libcamera
#else
        return notBuilt<Camera>(*uri, "camera", "AM_WITH_LIBCAMERA");
#endif
    }
    if (s == "v4l2") {
#ifdef AM_HAVE_V4L2
        return openV4l2Camera(*uri, config);
#else
        return notBuilt<Camera>(*uri, "camera", "AM_WITH_V4L2");
#endif
    }
    return fail("camera '" + text + "': unknown scheme '" + s +
                "' (expected libcamera, v4l2, file or synthetic)");
}

Result<std::unique_ptr<Display>> openDisplay(const std::string& text, const DisplayConfig& config) {
    auto uri = Uri::parse(text);
    if (!uri) return Error{"display: " + uri.error()};
    const std::string& s = uri->scheme;
    if (s == "headless") return openHeadlessDisplay(*uri, config);
    if (s == "none") {
        if (!uri->path.empty() || !uri->params.empty())
            return fail("display '" + text + "': 'none' takes no path or parameters");
        return std::unique_ptr<Display>(std::make_unique<NoDisplay>());
    }
    if (s == "kms") {
#ifdef AM_HAVE_KMS
        return openKmsDisplay(*uri, config);
#else
        return notBuilt<Display>(*uri, "display", "AM_WITH_KMS");
#endif
    }
    return fail("display '" + text + "': unknown scheme '" + s +
                "' (expected kms, headless or none)");
}

Result<std::unique_ptr<Button>> openButton(const std::string& text, const ButtonConfig& config) {
    auto uri = Uri::parse(text);
    if (!uri) return Error{"button: " + uri.error()};
    const std::string& s = uri->scheme;
    if (s == "script") return openScriptButton(*uri, config);
    if (s == "none") {
        if (!uri->path.empty() || !uri->params.empty())
            return fail("button '" + text + "': 'none' takes no path or parameters");
        return std::unique_ptr<Button>(std::make_unique<NoButton>());
    }
    if (s == "gpiod") {
#ifdef AM_HAVE_GPIOD
        return openGpiodButton(*uri, config);
#else
        return notBuilt<Button>(*uri, "button", "AM_WITH_GPIOD");
#endif
    }
    return fail("button '" + text + "': unknown scheme '" + s +
                "' (expected gpiod, script or none)");
}

}  // namespace am::hal
