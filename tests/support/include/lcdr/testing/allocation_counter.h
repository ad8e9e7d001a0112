// Counts heap allocations in a test binary, to show that a real-time path allocates nothing.
//
// A binary that links lcdr::test_allocations has the global operator new / delete replaced by
// counting versions (for the whole binary), so such a test is usually a binary of its own. Count
// only around the code under test, and check with counterWorks() that the counter counts at all.
#pragma once

#include <cstdint>

namespace lcdr::testing {

/// Calls of the global operator new (all forms) since the program started.
std::int64_t allocations();

/// The allocations made while fn() ran.
template <class F>
std::int64_t allocationsDuring(F&& fn) {
  const std::int64_t before = allocations();
  fn();
  return allocations() - before;
}

/// True if an allocation through operator new is counted (the replacement is linked in).
bool counterWorks();

}  // namespace lcdr::testing
