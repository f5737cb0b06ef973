// The daemon's control requests over the real-time core: protocol commands -> RtCore posts,
// replies and status JSON; runs on the socket thread, never touches the loop's data directly.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/calibration_store.h"
#include "firmware/control_protocol.h"
#include "firmware/control_socket.h"
#include "firmware/rt_core.h"

namespace crawl6::firmware {

// What requests are checked against that only the tables decide: gaits (with step, turn and
// whether a drive may choose them) and drive's axes. Joint limits are left at 0 (they follow the
// calibration: CoreCommandHandler::limits fills them).
control::ProtocolLimits table_limits(const tables::TableSet& tables);

// drive's mapping, the socket thread's half (firmware/drive.h): the CoreCommand for a parsed
// `drive V W [period S]` under heading trim trim_deg_per_cycle, and the reply text naming the
// gait chosen, its step and turn per cycle and the period. crawl6-sim scripts use it too.
CoreCommand drive_core_command(const tables::TableSet& tables, const control::Command& c, double trim_deg_per_cycle,
                               double deadman_s, std::string* reply_text);

// Latest core snapshot, shared between the main thread (writer, from RtCore::read_status) and
// the socket thread (reader), plus the last distinct fault reasons for `status`.
class StatusCache {
 public:
  static constexpr std::size_t kFaultHistory = 16;
  void update(const CoreStatus& s);
  CoreStatus latest();
  std::vector<std::string> faults();

 private:
  std::mutex mutex_;
  CoreStatus latest_;
  std::string last_reason_;
  std::vector<std::string> faults_;
};

// control::CommandHandler over the real-time core. Each request is posted through
// RtCore::post / post_calibration (lock-free rings) and waits for the loop's reply (one tick,
// at most reply_timeout_ns), then for a snapshot newer than the reply so the next request reads
// its own write. Joint-limit checks of set/jog and the calib zero arithmetic happen here, in the
// calibration the core uses (active_, which follows only what the core took). A calibration
// from calib load / calib zero must pass check_calibration_limits against the tables; the core
// is given their effective_calibrations (and must have been built with those of `active`), so
// a commanded angle is always one the chip drives.
class CoreCommandHandler final : public control::CommandHandler {
 public:
  CoreCommandHandler(RtCore& core, const tables::TableSet& tables, const CalibrationSet& active,
                     std::string calibration_path, double loop_rate_hz, StatusCache& cache,
                     std::int64_t reply_timeout_ns = 1'000'000'000);

  control::ProtocolLimits limits() override;
  control::Reply execute(const control::Command& c) override;

 private:
  control::Reply confirmed_off(control::Reply r);
  control::Reply calib_zero(int servo);
  control::Reply drive(const control::Command& c);
  control::Reply apply_calibration(const CalibrationSet& next, const std::string& ok_text);
  control::Reply run(const CoreCommand& c, const std::string& ok_text);
  template <typename Post>
  control::Reply run(const Post& post, const std::string& ok_text);
  void wait_for_snapshot_after(std::int64_t tick_before);
  // PWM period the core's output stage runs at (fixed once the driver is up).
  double period_us() const { return core_.output().period_us(); }
  // Servo index i's calibration in use, joint limits narrowed to what the chip drives.
  ServoCalibration effective(int i) const { return effective_calibration(active_.servos[i], period_us()); }
  std::string status_json();

  RtCore& core_;
  const tables::TableSet& tables_;
  CalibrationSet active_;  // what the core uses (socket thread only)
  std::string calibration_path_;
  double loop_rate_hz_;
  StatusCache& cache_;
  std::int64_t reply_timeout_ns_;
};

// The socket's line handler: one protocol request line in, one reply line out.
class ProtocolLines final : public control::LineHandler {
 public:
  explicit ProtocolLines(control::CommandHandler& handler) : handler_(handler) {}
  std::string handle_line(std::string_view line) override { return control::handle_request(line, handler_); }
  std::string too_long_reply(std::size_t n) override { return control::line_too_long_reply(n); }

 private:
  control::CommandHandler& handler_;
};

}  // namespace crawl6::firmware
