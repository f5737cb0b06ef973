// The tests' shared helpers: CMocka, the source tree, a temp dir, and assert_near that says by how much.
#pragma once

#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "tests/support/cmocka_cpp.h"
#include "tests/support/source_tree.h"

namespace crawl6::test {

// A fresh directory under $TMPDIR (or /tmp), removed with everything in it at destruction: parallel
// tests never share a path. (A failed CMocka assertion longjmps past the destructor and leaves it.)
class TempDir {
 public:
  TempDir() {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base && *base ? base : "/tmp") + "/crawl6-test-XXXXXX";
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp " + tmpl + ": " + std::strerror(errno));
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ignored;  // a leftover temp dir must not fail the test
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// |a - b| <= tol, else a CMocka failure at the caller's file:line naming both expressions, their
// values, the difference and the tolerance. NaN on either side fails.
inline void assert_near_at(double a, double b, double tol, const char* a_text, const char* b_text, const char* file,
                           int line) {
  const double diff = std::fabs(a - b);
  if (diff <= tol) return;
  // Shortest text that reads back as the same double: 0.30000000000000004 and 0.3 differ in print too.
  auto text = [](double v) {
    char buf[32];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  };
  print_error("ERROR: %s = %s, %s = %s: |difference| %.3g > tolerance %.3g\n", a_text, text(a).c_str(), b_text,
              text(b).c_str(), diff, tol);
  _fail(file, line);
}

// `part` occurs in `text`, else a CMocka failure at the caller's file:line showing both.
inline void expect_contains_at(const std::string& text, const std::string& part, const char* file, int line) {
  if (text.find(part) != std::string::npos) return;
  print_error("ERROR: \"%s\"\n does not contain \"%s\"\n", text.c_str(), part.c_str());
  _fail(file, line);
}

}  // namespace crawl6::test

#define expect_contains(text, part) ::crawl6::test::expect_contains_at((text), (part), __FILE__, __LINE__)
#define assert_near(a, b, tol) ::crawl6::test::assert_near_at((a), (b), (tol), #a, #b, __FILE__, __LINE__)
