// Host-only test of RtCore's status triple buffer read from a second thread (qemu-arm user mode
// here crashes on any std::thread, so this stays out of the armhf run).
#include <atomic>
#include <chrono>
#include <thread>

#include "tests/firmware/core_harness.h"

using namespace crawl6;

static void status_can_be_read_from_another_thread(void**) {
  test::CoreHarness b;
  assert_true(b.call(firmware::CoreCommand::simple(firmware::CommandKind::stand)).ok);
  const std::int64_t final_tick = 2000;  // call() ran tick 0, run(2000) runs 1..2000
  std::int64_t last_tick = -1;
  bool monotonic = true;
  std::thread reader([&] {
    firmware::CoreStatus s;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (last_tick < final_tick && std::chrono::steady_clock::now() < give_up) {
      if (b.core.read_status(&s)) {
        if (s.tick < last_tick) monotonic = false;
        last_tick = s.tick;
      }
    }
  });
  b.run(2000);
  reader.join();
  assert_true(monotonic);
  assert_int_equal(last_tick, final_tick);  // the latest snapshot always gets through
}

static void commands_can_be_posted_from_another_thread(void**) {
  test::CoreHarness b;
  std::atomic<bool> go{true};
  int ok_replies = 0, replies = 0;
  std::thread control([&] {
    char err[firmware::kErrorChars];
    std::uint32_t seq;
    for (int i = 0; i < 200; ++i) {
      const auto c = (i % 2) ? firmware::CoreCommand::simple(firmware::CommandKind::off)
                             : firmware::CoreCommand::simple(firmware::CommandKind::stand);
      while (!b.core.post(c, &seq, err, sizeof err)) std::this_thread::yield();
      firmware::CoreReply r;
      while (!b.core.take_reply(&r)) std::this_thread::yield();
      ++replies;
      if (r.ok && r.seq == seq) ++ok_replies;
    }
    go.store(false);
  });
  while (go.load()) b.run(1);
  control.join();
  assert_int_equal(replies, 200);
  assert_int_equal(ok_replies, 200);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(status_can_be_read_from_another_thread),
      cmocka_unit_test(commands_can_be_posted_from_another_thread),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
