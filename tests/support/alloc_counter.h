// Counting allocator for the real-time tests: while a CountAllocations is alive on a thread,
// every allocation that thread makes is counted — operator new in all its forms and, outside
// the sanitizer builds (whose runtimes own malloc), the C allocator itself (malloc, calloc,
// realloc, aligned_alloc, posix_memalign, memalign), so that a std::vector, a std::string, fmt
// or a C library call cannot slip through. Other threads (a virtual bus serving the test) are
// not counted. Link tests/support/alloc_counter.cpp into the test binary.
#pragma once

namespace smc::test {

// Whether malloc itself is counted in this build (false under ASan/TSan: operator new only).
bool counts_malloc();

class CountAllocations {
 public:
  CountAllocations();   // starts counting on the calling thread (from 0)
  ~CountAllocations();  // stops
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const;  // allocations so far on this thread
};

}  // namespace smc::test
