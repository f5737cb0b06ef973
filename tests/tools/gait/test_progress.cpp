// tools/gait/progress: the progress line's text (pure) and how it is drawn on a terminal or a log.
#include <cstdio>
#include <string>

#include "tests/support/cmocka_cpp.h"
#include "tools/gait/progress.h"

using crawl6::tools::gait::format_progress;
using crawl6::tools::gait::ProgressLine;

namespace {

bool starts_with(const std::string& s, const std::string& head) { return s.compare(0, head.size(), head) == 0; }
bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string drawn(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s.push_back(static_cast<char>(c));
  return s;
}

void progress_text_shows_rate_and_eta(void**) {
  assert_string_equal(format_progress("configs", 250000, 500000, 10.0).c_str(),
                      "configs 250000/500000  50.0%  25.0 k/s  ETA 0:10");
  assert_string_equal(format_progress("paths", 5, 50, 10.0).c_str(), "paths 5/50  10.0%  0.5 /s  ETA 1:30");
  // No ETA before the first result or after the last.
  assert_string_equal(format_progress("configs", 0, 9, 1.0).c_str(), "configs 0/9   0.0%  0.0 /s");
  assert_string_equal(format_progress("configs", 9, 9, 3.0).c_str(), "configs 9/9 100.0%  3.0 /s");
}

void finish_line_is_rewritten_in_place_on_a_terminal_and_plain_in_a_log(void**) {
  for (const bool tty : {true, false}) {
    std::FILE* f = std::tmpfile();
    assert_non_null(f);
    ProgressLine line(f, "configs", 9, tty);
    line.finish(9);
    const std::string s = drawn(f);
    assert_true(starts_with(s, std::string(tty ? "\r" : "") + "configs 9/9 100.0%"));
    assert_true(ends_with(s, std::string(" s") + (tty ? "\x1b[K" : "") + "\n"));
    assert_true(s.find("  in ") != std::string::npos);
    std::fclose(f);
  }
}

void null_stream_draws_nothing(void**) {
  ProgressLine line(nullptr, "configs", 9, true);
  line.update(3);
  line.finish(9);  // must not touch a stream
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(progress_text_shows_rate_and_eta),
      cmocka_unit_test(finish_line_is_rewritten_in_place_on_a_terminal_and_plain_in_a_log),
      cmocka_unit_test(null_stream_draws_nothing),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
