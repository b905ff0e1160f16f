// A test that cannot run on this machine (no EGL display, no reference data) skips with the
// reason, except under CI (CI=true): CI has what these tests need, so there the same reason
// fails the test instead of letting a green run hide that nothing was checked (STYLE.md).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

namespace am::test {

inline bool underCi() {
    const char* ci = std::getenv("CI");
    return ci != nullptr && std::strcmp(ci, "true") == 0;
}

}  // namespace am::test

#define AM_SKIP_UNLESS_CI(reason)                                                         \
    do {                                                                                  \
        if (::am::test::underCi()) FAIL() << "CI=true, so this is a failure: " << reason; \
        GTEST_SKIP() << reason;                                                           \
    } while (0)
