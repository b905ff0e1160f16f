#include "app/json.h"

#include <nlohmann/json.hpp>

namespace am::app {

const JsonValue* JsonValue::find(std::string_view path) const {
    const JsonValue* v = this;
    while (v) {
        const size_t dot = path.find('.');
        const std::string_view key = path.substr(0, dot);
        const JsonValue* next = nullptr;
        if (v->type == Type::Object)
            for (const auto& [k, member] : v->object)
                if (k == key) next = &member;
        if (!next || dot == std::string_view::npos) return next;
        v = next;
        path = path.substr(dot + 1);
    }
    return nullptr;
}

namespace {

// The status file nests three deep; a document nested further is not one.
constexpr int kMaxDepth = 32;
// ordered_json keeps the members in the document's order.
using Json = nlohmann::ordered_json;

bool convert(const Json& in, JsonValue& out, int depth) {
    if (depth > kMaxDepth) return false;
    switch (in.type()) {
        case Json::value_t::null:
            out.type = JsonValue::Type::Null;
            return true;
        case Json::value_t::boolean:
            out.type = JsonValue::Type::Bool;
            out.boolean = in.get<bool>();
            return true;
        case Json::value_t::number_integer:
        case Json::value_t::number_unsigned:
        case Json::value_t::number_float:
            out.type = JsonValue::Type::Number;
            out.number = in.get<double>();
            return true;
        case Json::value_t::string:
            out.type = JsonValue::Type::String;
            out.string = in.get_ref<const std::string&>();
            return true;
        case Json::value_t::array:
            out.type = JsonValue::Type::Array;
            out.array.resize(in.size());
            for (size_t i = 0; i < in.size(); ++i)
                if (!convert(in[i], out.array[i], depth + 1)) return false;
            return true;
        case Json::value_t::object:
            out.type = JsonValue::Type::Object;
            for (auto it = in.begin(); it != in.end(); ++it) {
                out.object.push_back(JsonMember{it.key(), JsonValue{}});
                if (!convert(it.value(), out.object.back().value, depth + 1)) return false;
            }
            return true;
        case Json::value_t::binary:
        case Json::value_t::discarded:
            return false;
    }
    return false;
}

// nlohmann's message without its "[json.exception.parse_error.101] " tag.
std::string message(const nlohmann::json::exception& e) {
    const std::string what = e.what();
    const size_t tag = what.find("] ");
    return tag == std::string::npos ? what : what.substr(tag + 2);
}

}  // namespace

Result<JsonValue> parseJson(std::string_view text) {
    Json parsed;
    try {
        parsed = Json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::parse_error& e) {
        // e.byte counts from 1 (the character the parser stopped at).
        const size_t offset = e.byte > 0 ? e.byte - 1 : 0;
        return fail("json: offset " + std::to_string(offset) + ": " + message(e));
    } catch (const nlohmann::json::exception& e) {  // e.g. a number out of range
        return fail("json: offset 0: " + message(e));
    }
    JsonValue v;
    if (!convert(parsed, v, 0))
        return fail("json: offset 0: nested more than " + std::to_string(kMaxDepth) + " deep");
    return v;
}

}  // namespace am::app
