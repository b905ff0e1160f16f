// avatar-tool eval prints "name value" lines; the tests read them back by name.
#pragma once

#include <map>
#include <sstream>
#include <string>

namespace am::test {

inline std::map<std::string, double> parseEvalOutput(const std::string& out) {
    std::map<std::string, double> figures;
    std::istringstream in(out);
    std::string name;
    double value;
    while (in >> name >> value) figures[name] = value;
    return figures;
}

}  // namespace am::test
