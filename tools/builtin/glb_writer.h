// A glTF 2.0 binary (.glb) being written: the JSON document, which the caller fills and may
// edit, and one binary buffer that bufferViews and accessors are appended to. Used by
// `avatar-tool export-builtin-glb` and by the tests that write glTF files for the loader.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace am::tool {

class GlbWriter {
public:
    nlohmann::json json = {{"asset", {{"version", "2.0"}}}};
    std::string bin;  // buffer 0

    // A bufferView over `size` bytes appended to buffer 0 (4-byte aligned, as glTF asks).
    int addView(const void* bytes, size_t size);
    // An accessor over a new view of the bytes (componentType as glTF numbers it, e.g. 5126
    // float, 5125 unsigned int; type "SCALAR", "VEC2", "VEC3").
    int addAccessor(const void* bytes, size_t size, int componentType, const char* type,
                    size_t count);
    template <class T>
    int addAccessor(const std::vector<T>& values, int componentType, const char* type,
                    size_t count) {
        return addAccessor(values.data(), values.size() * sizeof(T), componentType, type, count);
    }

    // The .glb: 12-byte header, the JSON chunk (padded with spaces), the BIN chunk (padded
    // with zeros) when the buffer holds anything.
    std::string glb() const;
};

}  // namespace am::tool
