// crawl6ctl drive: key map, re-send timing and status line (no terminal, no socket here).
#include "tools/ctl/ctl_drive.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "tools/ctl/ctl_format.h"

namespace crawl6::ctl {

namespace {

double step(double x, double d) { return std::clamp(std::round((x + d) / kDriveStep) * kDriveStep, -1.0, 1.0); }

std::string fmt(double v) { return format_number(std::fabs(v) < 1e-12 ? 0.0 : v); }

}  // namespace

std::string drive_line(const DriveState& st) {
  std::string line = "drive " + fmt(st.v) + " " + fmt(st.w);
  if (st.period_s > 0 && (st.v != 0 || st.w != 0)) line += " period " + fmt(st.period_s);
  return line;
}

DriveAction interpret_drive_key(const Key& key, DriveState& st, double base_period_s) {
  DriveAction a;
  auto send = [&](std::string note) {
    a.kind = DriveAction::Kind::send;
    a.line = drive_line(st);
    a.note = std::move(note);
  };
  auto request_note = [&] { return "V " + fmt(st.v) + " W " + fmt(st.w); };
  auto period = [&](double d) {
    const double from = st.period_s > 0 ? st.period_s : (base_period_s > 0 ? base_period_s : 20.0);
    st.period_s = std::max(kDriveMinPeriodS, from + d);
    if (st.v == 0 && st.w == 0) {
      a.note = "period " + fmt(st.period_s) + " s (for the next drive)";
      return;
    }
    send("period " + fmt(st.period_s) + " s");
  };
  switch (key.kind) {
    case KeyKind::up: st.v = step(st.v, +kDriveStep); send(request_note()); break;
    case KeyKind::down: st.v = step(st.v, -kDriveStep); send(request_note()); break;
    case KeyKind::left: st.w = step(st.w, +kDriveStep); send(request_note()); break;
    case KeyKind::right: st.w = step(st.w, -kDriveStep); send(request_note()); break;
    case KeyKind::escape:
    case KeyKind::interrupt: a.kind = DriveAction::Kind::quit; break;
    case KeyKind::unknown: break;
    case KeyKind::character:
      if (key.ch == ' ') {
        st.v = st.w = 0;
        send("stop");
      } else if (key.ch == '+' || key.ch == '=') {
        period(+kDrivePeriodStepS);
      } else if (key.ch == '-' || key.ch == '_') {
        period(-kDrivePeriodStepS);
      } else if (key.ch == '0') {
        st.period_s = 0;
        if (st.v != 0 || st.w != 0) send("period paced by the request");
        else a.note = "period paced by the request";
      } else if (key.ch == 's') {
        a.kind = DriveAction::Kind::send;
        a.line = "stand";
      } else if (key.ch == 'h' || key.ch == '?') {
        a.kind = DriveAction::Kind::help;
      } else if (key.ch == 'q') {
        a.kind = DriveAction::Kind::quit;
      }
      break;
  }
  return a;
}

double next_resend_s(double last_sent_s, double deadman_s) { return last_sent_s + std::max(0.05, 0.4 * deadman_s); }

bool resend_due(const DriveState& st, double now_s, double last_sent_s, double deadman_s) {
  if (st.v == 0 && st.w == 0) return false;
  return now_s >= next_resend_s(last_sent_s, deadman_s);
}

std::string drive_status_line(const DriveState& st, const std::string& status_json, const std::string& gaits_json) {
  const nlohmann::json s = nlohmann::json::parse(status_json, nullptr, false);
  std::string line = "V " + fmt(st.v) + " W " + fmt(st.w) + " period " + (st.period_s > 0 ? fmt(st.period_s) + " s" : "paced");
  if (s.is_discarded() || !s.is_object()) return line + " | status unreadable";
  const std::string state = s.value("state", "?");
  const std::string gait = s.value("gait", "");
  line += " | " + state;
  if (!gait.empty()) {
    char ph[16];
    std::snprintf(ph, sizeof ph, "%.2f", s.value("phase", 0.0));
    line += " " + gait + " phase " + ph;
  }
  const nlohmann::json d = s.value("drive", nlohmann::json::object());
  const std::string drive_gait = d.value("gait", "");
  if (!drive_gait.empty()) {
    line += " | drive " + drive_gait;
    std::string step = "?", turn = "?";
    const nlohmann::json g = nlohmann::json::parse(gaits_json, nullptr, false);
    if (!g.is_discarded() && g.is_object() && g.contains("gaits")) {
      for (const auto& e : g["gaits"]) {
        if (e.value("name", "") != drive_gait || !e.contains("step_m")) continue;
        step = fmt(std::round(e["step_m"][0].get<double>() * 1e4) / 1e4) + " m";
        turn = fmt(std::round(e.value("rotation_deg", 0.0) * 100) / 100) + " deg";
      }
    }
    line += " step " + step + " turn " + turn + " per cycle";
    char dm[32];
    std::snprintf(dm, sizeof dm, "%.1f", d.value("deadman_remaining_s", 0.0));
    line += std::string(" | deadman ") + dm + " s";
  }
  const std::uint64_t stops = d.value("deadman_stops", static_cast<std::uint64_t>(0));
  if (stops > 0) line += " | deadman stops " + std::to_string(stops);
  return line;
}

const char* drive_keys_help() {
  return "Up/Down = faster forward / backward (V in steps of 0.5), Left/Right = turn left (anticlockwise) / "
         "right (W in steps of 0.5), space = stop (drive 0 0), +/- = period 2 s longer / shorter, 0 = period "
         "paced by the request, s = stand, h = help, q/Esc/Ctrl-C = quit (sends drive 0 0); the drive is "
         "re-sent before the daemon's deadman runs out";
}

}  // namespace crawl6::ctl
