#include "hal/uri.h"

#include <charconv>
#include <cstdio>

namespace am::hal {

namespace {

// A URI fits in one log line with its reason; a longer one is a mistake, not a device.
constexpr size_t kMaxUriBytes = 1024;

// The text with control characters (a NUL from a TOML "\u0000") as '?', for messages.
std::string printable(std::string_view text) {
    std::string out(text);
    for (char& c : out)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    return out;
}

}  // namespace

Result<Uri> Uri::parse(std::string_view text) {
    Uri uri;
    uri.text = std::string(text);
    if (text.empty()) return fail("empty device URI");
    if (text.size() > kMaxUriBytes)
        return fail("URI '" + printable(text.substr(0, 40)) + "...' is " +
                    std::to_string(text.size()) + " bytes long, more than " +
                    std::to_string(kMaxUriBytes));
    for (size_t i = 0; i < text.size(); ++i)
        if (const auto c = static_cast<unsigned char>(text[i]); c < 0x20 || c == 0x7f) {
            char code[8];
            std::snprintf(code, sizeof code, "0x%02x", c);
            return fail("URI '" + printable(text) + "': control character " + code + " at byte " +
                        std::to_string(i));
        }
    // "kms?mode=1280x720" has parameters but no path: the scheme ends at ':' or '?'.
    const size_t colon = text.find_first_of(":?");
    uri.scheme = std::string(text.substr(0, colon));
    if (uri.scheme.empty()) return fail("URI '" + uri.text + "': missing scheme before ':'");
    if (colon == std::string_view::npos) return uri;
    std::string_view rest = text.substr(text[colon] == ':' ? colon + 1 : colon);
    const size_t question = rest.find('?');
    uri.path = std::string(rest.substr(0, question));
    if (question == std::string_view::npos) return uri;
    std::string_view query = rest.substr(question + 1);
    while (!query.empty()) {
        const size_t amp = query.find('&');
        const std::string_view item = query.substr(0, amp);
        const size_t eq = item.find('=');
        if (eq == std::string_view::npos || eq == 0)
            return fail("URI '" + uri.text + "': parameter '" + std::string(item) +
                        "' is not key=value");
        uri.params.emplace(std::string(item.substr(0, eq)), std::string(item.substr(eq + 1)));
        if (amp == std::string_view::npos) break;
        query.remove_prefix(amp + 1);
    }
    return uri;
}

Result<long> Uri::intParam(std::string_view key, long fallback, long min, long max) const {
    const auto it = params.find(key);
    if (it == params.end()) return fallback;
    long value = 0;
    const std::string& s = it->second;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec != std::errc() || end != s.data() + s.size())
        return fail("URI '" + text + "': " + std::string(key) + "='" + s + "' is not an integer");
    if (value < min || value > max)
        return fail("URI '" + text + "': " + std::string(key) + "=" + s + " is out of range [" +
                    std::to_string(min) + ", " + std::to_string(max) + "]");
    return value;
}

Result<bool> Uri::boolParam(std::string_view key, bool fallback) const {
    const auto it = params.find(key);
    if (it == params.end()) return fallback;
    if (it->second == "1" || it->second == "true" || it->second == "yes") return true;
    if (it->second == "0" || it->second == "false" || it->second == "no") return false;
    return fail("URI '" + text + "': " + std::string(key) + "='" + it->second +
                "' is not a boolean (true/false)");
}

Status Uri::onlyParams(std::initializer_list<std::string_view> known) const {
    for (const auto& [key, value] : params) {
        bool found = false;
        for (std::string_view k : known) found = found || k == key;
        if (!found) {
            std::string list;
            for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
            return fail("URI '" + text + "': unknown parameter '" + key +
                        "' (known: " + (list.empty() ? "none" : list) + ")");
        }
    }
    return {};
}

}  // namespace am::hal
