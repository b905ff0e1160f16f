// Counts heap allocations (every operator new in the test program, all threads), so that
// tests can check that a per-frame path allocates nothing once warmed up:
//
//   const long before = am::test::allocations();
//   tracker.track(frame);
//   EXPECT_EQ(am::test::allocations() - before, 0);
#pragma once

namespace am::test {

long allocations();

}  // namespace am::test
