// Test access to the source tree: CTest sets CRAWL6_SOURCE_DIR (crawl6_add_test), else ".".
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace crawl6::test {

// Benches also run by hand, outside CTest: they pass the source dir they were configured from.
inline std::string source_dir(const char* fallback = ".") {
  const char* d = std::getenv("CRAWL6_SOURCE_DIR");
  return d ? d : fallback;
}

// Whole file as bytes ("" when it cannot be read; the caller's assertion says what was expected).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace crawl6::test
