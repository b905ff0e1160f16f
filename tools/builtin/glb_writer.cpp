#include "glb_writer.h"

#include <cstdint>

namespace am::tool {

int GlbWriter::addView(const void* bytes, size_t size) {
    while (bin.size() % 4) bin.push_back('\0');
    json["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}});
    bin.append(static_cast<const char*>(bytes), size);
    return static_cast<int>(json["bufferViews"].size()) - 1;
}

int GlbWriter::addAccessor(const void* bytes, size_t size, int componentType, const char* type,
                           size_t count) {
    const int view = addView(bytes, size);
    json["accessors"].push_back(
        {{"bufferView", view}, {"componentType", componentType}, {"count", count}, {"type", type}});
    return static_cast<int>(json["accessors"].size()) - 1;
}

std::string GlbWriter::glb() const {
    nlohmann::json doc = json;
    if (!bin.empty()) doc["buffers"] = {{{"byteLength", bin.size()}}};
    std::string text = doc.dump();
    while (text.size() % 4) text.push_back(' ');
    std::string data = bin;
    while (data.size() % 4) data.push_back('\0');
    std::string out;
    auto u32 = [&](size_t v) {
        for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
    };
    const size_t total = 12 + 8 + text.size() + (data.empty() ? 0 : 8 + data.size());
    out.append("glTF");
    u32(2);
    u32(total);
    u32(text.size());
    u32(0x4E4F534A);  // JSON
    out += text;
    if (!data.empty()) {
        u32(data.size());
        u32(0x004E4942);  // BIN
        out += data;
    }
    return out;
}

}  // namespace am::tool
