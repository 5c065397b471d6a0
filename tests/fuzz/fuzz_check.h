// FUZZ_CHECK(condition, what): an invariant of a fuzz target. When it does
// not hold, the target prints what broke and aborts, which libFuzzer (and
// the replay driver's test) records as a crash with the input that caused
// it. Plain assert() would vanish in Release builds.
#pragma once

#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(condition, what)                                          \
  do {                                                                       \
    if (!(condition)) {                                                      \
      std::fprintf(stderr, "%s:%d: invariant broken: %s (%s)\n", __FILE__,   \
                   __LINE__, #condition, what);                              \
      std::abort();                                                          \
    }                                                                        \
  } while (false)
