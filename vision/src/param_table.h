// One table per parameter set: each numeric field with its name (as spelled in the struct,
// the name config files and tools use) and its closed range. validate() of every parameter
// struct in vision checks its table with checkRanges(), so each bad value fails the same way:
// "head pose: levels 7 outside 1..5".
#pragma once

#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

#include "core/result.h"

namespace am::vision {

template <class P>
struct ParamRange {
    std::string_view name;
    std::variant<int P::*, float P::*, double P::*> field;
    double lo, hi;

    double get(const P& p) const {
        return std::visit([&](auto m) { return static_cast<double>(p.*m); }, field);
    }
    // Integer fields take the nearest integer.
    void set(P& p, double v) const {
        std::visit(
            [&](auto m) {
                using T = std::remove_reference_t<decltype(p.*m)>;
                if constexpr (std::is_integral_v<T>)
                    p.*m = static_cast<T>(std::lround(v));
                else
                    p.*m = static_cast<T>(v);
            },
            field);
    }
};

// Shortest text of a number: 5, 0.1, 1e-06.
inline std::string paramText(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

// The first field outside its range (NaN included) fails, as "SET: NAME VALUE outside LO..HI".
template <class P>
Status checkRanges(std::string_view set, const P& p, std::span<const ParamRange<P>> table) {
    for (const ParamRange<P>& r : table) {
        const double v = r.get(p);
        if (!(v >= r.lo && v <= r.hi))
            return fail(std::string(set) + ": " + std::string(r.name) + " " + paramText(v) +
                        " outside " + paramText(r.lo) + ".." + paramText(r.hi));
    }
    return {};
}

}  // namespace am::vision
