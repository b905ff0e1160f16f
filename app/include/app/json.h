// JSON for the status file: `avatar-mirror --status` and the tests read with it what the
// mirror writes. Parsed by nlohmann/json (Debian's nlohmann-json3-dev, strict RFC 8259) into
// this small value tree. Not for per-frame use (it allocates).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace am::app {

struct JsonMember;

struct JsonValue {
    enum class Type { Null, Bool, Number, String, Array, Object };
    Type type = Type::Null;
    bool boolean = false;
    double number = 0;
    std::string string;
    std::vector<JsonValue> array;
    std::vector<JsonMember> object;  // in the document's order

    // The member `key` of an object (nullptr when absent or not an object). A dotted path
    // ("latency_ms.track.p95") walks nested objects.
    const JsonValue* find(std::string_view path) const;
    bool isNumber() const { return type == Type::Number; }
    bool isString() const { return type == Type::String; }
};

// An object's member. A struct of its own, not std::pair: a pair holding the JsonValue being
// defined is an incomplete type to clang's std::vector.
struct JsonMember {
    std::string key;
    JsonValue value;
};

// The whole text must be one JSON value (whitespace around it allowed); errors say where.
Result<JsonValue> parseJson(std::string_view text);

}  // namespace am::app
