// In-test daemon behaviour for crawl6ctl tests: the real protocol parser in front of a robot
// that keeps commanded angles and formats status and calib show as crawl6d does.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "firmware/calibration_store.h"
#include "firmware/control_protocol.h"
#include "tests/tools/fake_daemon.h"

namespace crawl6::test {

namespace proto = crawl6::firmware::control;

// Daemon behaviour behind the real protocol parser: keeps commanded angles, answers status
// and calib show the way crawl6d formats them. `reject` may refuse a command.
class FakeRobot final : public proto::CommandHandler {
 public:
  FakeRobot() {
    calibration_ = crawl6::firmware::default_calibration();
    calibration_.servos[1].direction = -1;
    calibration_.servos[1].us_per_rad = 600;
    status_.state = "standing";
    status_.outputs_on = true;
  }
  proto::ProtocolLimits limits() override {
    proto::ProtocolLimits l;
    l.gaits = {{"crawl_forward", "forward crawl", 20, 10, 40}, {"turn_left", "turn on the spot", 24, 12, 48}};
    l.min_angle_deg.fill(-30);
    l.max_angle_deg.fill(30);
    return l;
  }
  proto::Reply execute(const proto::Command& c) override {
    if (reject) {
      if (auto why = reject(c)) return {false, *why};
    }
    switch (c.kind) {
      case proto::CommandKind::status: return {true, proto::format_status_json(status_)};
      case proto::CommandKind::calib_show: return {true, crawl6::firmware::calibration_json(calibration_)};
      case proto::CommandKind::set:
        if (moves) status_.commanded_deg[c.servo - 1] = c.angle_deg;
        return {true, ""};
      case proto::CommandKind::jog:
        status_.commanded_deg[c.servo - 1] += c.angle_deg;
        return {true, ""};
      case proto::CommandKind::relax:
      case proto::CommandKind::hold:
        status_.relaxed[c.servo - 1] = c.kind == proto::CommandKind::relax;
        return {true, ""};
      case proto::CommandKind::calib_save: return {true, "saved /var/lib/crawl6/calibration.toml"};
      default: return {true, ""};
    }
  }

  proto::StatusSnapshot status_;
  crawl6::firmware::CalibrationSet calibration_;
  std::function<std::optional<std::string>(const proto::Command&)> reject;
  bool moves = true;  // false: set is accepted but the servo never arrives
};

// A FakeDaemon on a temp socket answering through FakeRobot. The daemon starts (forks) at
// the first sock(), so a test sets up `robot` first.
class RobotFixture {
 public:
  TempDir dir;
  FakeRobot robot;

  const std::string& sock() {
    if (!daemon_) {
      daemon_ = std::make_unique<FakeDaemon>(socket_, [this](const std::string& line) {
        return proto::handle_request(line, robot);
      });
    }
    return socket_;
  }
  std::vector<std::string> lines() { return daemon_ ? daemon_->lines() : std::vector<std::string>{}; }

 private:
  std::string socket_ = dir.file("control.sock");
  std::unique_ptr<FakeDaemon> daemon_;
};

}  // namespace crawl6::test
