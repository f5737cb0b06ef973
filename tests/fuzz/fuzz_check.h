// Invariant checks of the libFuzzer harnesses: a broken invariant prints why and aborts, which
// libFuzzer records as a crash with the input that caused it.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace crawl6::fuzz {

[[noreturn]] inline void invariant_failed(const char* expr, const std::string& detail, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: invariant broken: %s\n  %s\n", file, line, expr, detail.c_str());
  std::abort();
}

}  // namespace crawl6::fuzz

// FUZZ_CHECK(cond, detail): detail is any expression convertible to std::string.
#define FUZZ_CHECK(cond, detail)                                                     \
  do {                                                                               \
    if (!(cond)) ::crawl6::fuzz::invariant_failed(#cond, (detail), __FILE__, __LINE__); \
  } while (false)
