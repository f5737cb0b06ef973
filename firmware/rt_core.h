// Real-time core of crawl6d: the tick (commands, safety, controller, output) plus the lock-free
// mailbox and status snapshot through which the control thread talks to it.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "firmware/controller.h"
#include "firmware/loop.h"
#include "firmware/output_stage.h"
#include "firmware/safety.h"
#include "tables/gait_table.h"

namespace crawl6::firmware {

// Single-producer single-consumer ring of plain data, no locks, no allocation.
template <typename T, std::size_t N>
class SpscRing {
 public:
  bool push(const T& v) {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) == N) return false;
    slots_[h % N] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  bool pop(T* v) {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return false;
    *v = slots_[t % N];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  // Producer side: no room for another push.
  bool full() const {
    return head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_acquire) == N;
  }

 private:
  std::array<T, N> slots_{};
  std::atomic<std::size_t> head_{0};
  std::atomic<std::size_t> tail_{0};
};

// Wait-free triple buffer: one writer publishes whole snapshots, one reader takes the latest.
template <typename T>
class TripleBuffer {
 public:
  T& back() { return bufs_[back_]; }
  void publish() {
    back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndex;
  }
  // True and *out filled when a snapshot newer than the last read was published.
  bool read(T* out) {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) {
      *out = bufs_[front_];
      return false;
    }
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    *out = bufs_[front_];
    return true;
  }

 private:
  static constexpr unsigned kFresh = 4;
  static constexpr unsigned kIndex = 3;
  std::array<T, 3> bufs_{};
  unsigned back_ = 0;
  std::atomic<unsigned> middle_{1};
  unsigned front_ = 2;
};

// The core's answer to one CoreCommand (the line sent back to a client is control::Reply).
struct CoreReply {
  std::uint32_t seq = 0;
  bool ok = false;
  char message[kErrorChars] = {};  // error text when !ok
};

// The core's state after a tick, as published to the main thread (formatted for `status` as
// control::StatusSnapshot). Plain data; strings are copied in.
struct CoreStatus {
  std::int64_t tick = 0;
  State state = State::off;
  Stage stage = Stage::none;
  char gait[kGaitNameChars] = {};
  char next_gait[kGaitNameChars] = {};  // queued by a walk while walking, "" when none
  double phase = 0.0;
  std::int64_t cycle = 0;
  std::int64_t cycles_requested = 0;
  bool drive_active = false;             // a drive is in force (re-sent within the deadman)
  char drive_gait[kGaitNameChars] = {};  // the gait it asked for ("" when not driving)
  double drive_v = 0.0;                  // its request, fractions of the maximum
  double drive_w = 0.0;
  double drive_deadman_remaining_s = 0.0;
  std::int64_t deadman_stops = 0;        // drives stopped by the deadman since start
  double period_s = 0.0;         // effective; eases toward period_target_s after a period change
  double period_target_s = 0.0;
  bool outputs_live = false;     // the chip may drive pulses: false only once read back all off
  bool relaxed[kServos] = {};    // channel full off while the others are driven
  double commanded_angle_rad[kServos] = {};
  double target_angle_rad[kServos] = {};  // where jog/stand/the table is taking each servo
  std::uint16_t counts[kServos] = {};  // what the chip acknowledged last (0 when off or relaxed)
  TimingSummary period_error;  // loop wake - deadline
  TimingSummary compute;       // tick body time
  std::int64_t overruns = 0;
  std::int64_t missed_streak = 0;
  unsigned bus_failures = 0;
  bool estop_active = false;
  bool terminating = false;
  char fault_reason[kReasonChars] = {};
};

struct CoreConfig {
  ControllerConfig controller;  // its joint limits are overwritten from the calibrations
  DeadbandConfig deadband;
  SafetyConfig safety;
  int timing_summary_every_ticks = 10;  // percentiles are O(bins): not every tick
};

class RtCore final : public LoopBody {
 public:
  static constexpr std::size_t kMailboxSlots = 8;
  static constexpr int kCommandsPerTick = 4;

  // tables pass tables::validate and carry the robot hash the config names; cal[0..5] pass
  // validate_calibrations; the driver is init()ed. All must outlive the core.
  RtCore(const tables::TableSet& tables, const ServoCalibration* cal, hal::pca9685::Driver& driver,
         const CoreConfig& config, const SafetyLines& lines);
  RtCore(const RtCore&) = delete;
  RtCore& operator=(const RtCore&) = delete;

  // --- control thread (exactly one) ---
  // Static checks at once (err filled, false); else queued for the next tick, *seq set.
  // The tick checks the state and sends a CoreReply with the same seq.
  bool post(const CoreCommand& c, std::uint32_t* seq, char* err, std::size_t err_size);
  // A new calibration for the running core (calib zero / calib load). Checked here with
  // validate_calibrations (err names servo and field; nothing queued); the tick then applies
  // it only where it moves nothing at once: not while walking, no channel change and no held
  // pulse outside the new limits while the outputs are on (OutputStage::accepts). Applied,
  // each held pulse keeps its value (the commanded angles are re-expressed in the new
  // calibration) and the controller ramps from there under the slew limit. CoreReply like post().
  bool post_calibration(const ServoCalibration* cal, std::uint32_t* seq, char* err, std::size_t err_size);
  bool take_reply(CoreReply* r) { return replies_.pop(r); }
  // Latest snapshot (true when it is newer than the previous read).
  bool read_status(CoreStatus* s) { return status_.read(s); }

  // --- any thread, async-signal-safe (one atomic store) ---
  // SIGTERM: park at the next transition point within terminate_timeout_s, then shut down
  // through the safety path; tick() then returns false and the loop ends.
  // `signo` only names the signal in the shutdown reason ("SIGINT: outputs off").
  void request_terminate(int signo = 15) {
    terminate_signo_.store(signo, std::memory_order_relaxed);
    terminate_.store(true, std::memory_order_release);
  }

  // --- loop thread ---
  bool tick(const TickInfo& info) override;
  bool finished() const { return finished_; }
  const Safety& safety() const { return safety_; }
  const OutputStage& output() const { return output_; }
  const Controller& controller() const { return controller_; }

 private:
  static ControllerConfig with_limits(ControllerConfig c, const ServoCalibration* cal);
  void handle(const CoreCommand& c, CoreReply* r);
  void handle_calibration(const ServoCalibration* cal, CoreReply* r);
  void enter_fault();
  void publish(const TickInfo& info);

  Controller controller_;
  OutputStage output_;
  Safety safety_;
  CoreConfig config_;
  SpscRing<std::pair<std::uint32_t, CoreCommand>, kMailboxSlots> mailbox_;
  struct CalibrationRequest {
    std::uint32_t seq = 0;
    ServoCalibration cal[kServos];
  };
  SpscRing<CalibrationRequest, 2> calibration_mailbox_;
  SpscRing<CoreReply, kMailboxSlots> replies_;
  TripleBuffer<CoreStatus> status_;
  std::uint32_t next_seq_ = 1;  // control thread only
  std::atomic<bool> terminate_{false};
  std::atomic<int> terminate_signo_{15};
  bool terminating_ = false;
  bool terminate_while_moving_ = false;  // walking/stopping when SIGTERM came
  std::int64_t terminate_deadline_ns_ = 0;
  bool finished_ = false;
  bool outputs_live_ = false;        // the chip may be driving pulses (not confirmed all off)
  bool chip_off_confirmed_ = true;   // Driver::init() left every channel full off
  TimingSummary period_summary_;
  TimingSummary compute_summary_;
};

}  // namespace crawl6::firmware
