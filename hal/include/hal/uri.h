// Device URIs: "scheme", "scheme:path" or "scheme:path?key=value&key=value".
#pragma once

#include <map>
#include <string>
#include <string_view>

#include "core/result.h"

namespace am::hal {

struct Uri {
    std::string text;    // as given, for messages
    std::string scheme;  // before the first ':'
    std::string path;    // between ':' and '?'
    std::map<std::string, std::string, std::less<>> params;

    static Result<Uri> parse(std::string_view text);

    // Typed access to a parameter; a malformed value is an error naming the key.
    Result<long> intParam(std::string_view key, long fallback, long min, long max) const;
    Result<bool> boolParam(std::string_view key, bool fallback) const;
    // An error naming the first parameter that is not in `known`, or success.
    Status onlyParams(std::initializer_list<std::string_view> known) const;
};

}  // namespace am::hal
