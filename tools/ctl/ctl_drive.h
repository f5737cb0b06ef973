// `crawl6ctl drive`, pure parts: what each key asks of the daemon, when to re-send the drive
// so the deadman never expires, and the status line (the terminal loop in ctl_app.cpp is thin).
#pragma once

#include <string>

#include "tools/ctl/ctl_keys.h"

namespace crawl6::ctl {

// The request being driven: fractions of the maximum, as `drive V W` takes them.
struct DriveState {
  double v = 0.0;         // forward (+) / backward (-), steps of kDriveStep in [-1, 1]
  double w = 0.0;         // turn anticlockwise / left (+) or clockwise / right (-)
  double period_s = 0.0;  // 0: paced by the request (the daemon's default); else sent as period S
};

constexpr double kDriveStep = 0.5;      // one arrow press
constexpr double kDrivePeriodStepS = 2.0;  // one +/- press
constexpr double kDriveMinPeriodS = 2.0;   // the daemon checks the gait's own range

struct DriveAction {
  enum class Kind { none, send, quit, help } kind = Kind::none;
  std::string line;  // send: the protocol line
  std::string note;  // what changed ("V 0.5 W 0", "period 22 s")
};

// Up/Down: V +-kDriveStep; Left/Right: W +-kDriveStep (left = anticlockwise); space: stop
// (V = W = 0); + / -: period +-kDrivePeriodStepS (a longer period is slower), starting from
// base_period_s (the period walking now, or the gait's default) when none was set; 0 returns to
// the paced default; s: stand; h/?: help; q/Esc/Ctrl-C: quit (the caller sends drive 0 0).
DriveAction interpret_drive_key(const Key& key, DriveState& state, double base_period_s);

// The protocol line of a state: "drive 0.5 -0.5" or "drive 1 0 period 24" (a stop is always
// plain "drive 0 0").
std::string drive_line(const DriveState& state);

// When the drive must go again: re-sent at 40 % of the deadman (two chances before it runs
// out), never more often than every 50 ms. Nothing to re-send while the request is 0.
double next_resend_s(double last_sent_s, double deadman_s);
bool resend_due(const DriveState& state, double now_s, double last_sent_s, double deadman_s);

// One status line from a status reply: state, gait and phase, the drive's request, its
// deadman; plus the gait's step and turn per cycle when known (from `gaits`, else "?").
std::string drive_status_line(const DriveState& state, const std::string& status_json, const std::string& gaits_json);

// The keys, for --help and the h key.
const char* drive_keys_help();

}  // namespace crawl6::ctl
