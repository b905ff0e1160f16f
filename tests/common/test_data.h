// Paths to the fixtures in tests/data (each folder carries its source and licence note).
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace am::test {

inline std::string dataPath(const std::string& relative) {
    return std::string(AM_TEST_DATA_DIR) + "/" + relative;
}

// A fresh, empty scratch directory under the build tree for one test.
inline std::string scratchDir(const std::string& name) {
    const std::filesystem::path dir = std::filesystem::path(AM_BINARY_DIR) / "test-scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

// The whole content of a file (empty when it cannot be read).
inline std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace am::test
