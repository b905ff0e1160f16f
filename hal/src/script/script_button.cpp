// The scripted button: presses at given frame numbers, for demos and tests.
//
//   script:F1,F2,...      a press when the app has processed F frames
//   script:F1,Lf2,...     an "L" prefix makes that one a long press
#include <algorithm>
#include <charconv>
#include <vector>

#include "backends.h"

namespace am::hal {
namespace {

class ScriptButton final : public Button {
public:
    struct Step {
        uint64_t frame;
        ButtonEvent event;
    };
    explicit ScriptButton(std::vector<Step> steps) : steps_(std::move(steps)) {}

    Status start() override { return {}; }

    bool poll(ButtonEvent& event, uint64_t frame, int64_t) override {
        if (next_ >= steps_.size() || steps_[next_].frame > frame) return false;
        event = steps_[next_++].event;
        return true;
    }

private:
    std::vector<Step> steps_;
    size_t next_ = 0;
};

}  // namespace

Result<std::unique_ptr<Button>> openScriptButton(const Uri& uri, const ButtonConfig&) {
    if (!uri.params.empty()) return fail("button '" + uri.text + "': script takes no parameters");
    std::vector<ScriptButton::Step> steps;
    std::string_view rest = uri.path;
    while (!rest.empty()) {
        const size_t comma = std::min(rest.find(','), rest.size());
        std::string_view item = rest.substr(0, comma);
        rest.remove_prefix(std::min(comma + 1, rest.size()));
        ButtonEvent event = ButtonEvent::Press;
        if (!item.empty() && (item.front() == 'L' || item.front() == 'l')) {
            event = ButtonEvent::LongPress;
            item.remove_prefix(1);
        }
        uint64_t frame = 0;
        const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), frame);
        if (item.empty() || ec != std::errc() || end != item.data() + item.size())
            return fail("button '" + uri.text + "': '" + std::string(item) +
                        "' is not a frame number (script:F1,F2,... or LF for a long press)");
        steps.push_back({frame, event});
    }
    if (steps.empty())
        return fail("button '" + uri.text + "': no frame numbers (script:F1,F2,...)");
    std::stable_sort(steps.begin(), steps.end(),
                     [](const auto& a, const auto& b) { return a.frame < b.frame; });
    return std::unique_ptr<Button>(std::make_unique<ScriptButton>(std::move(steps)));
}

}  // namespace am::hal
