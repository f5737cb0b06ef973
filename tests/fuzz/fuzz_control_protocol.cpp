// libFuzzer harness: one request line through handle_request, against a handler that checks
// every command it is handed lies within the limits it reported.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "firmware/control_protocol.h"
#include "tests/fuzz/fuzz_check.h"

using namespace crawl6::firmware::control;

namespace {

ProtocolLimits make_limits() {
  ProtocolLimits l;
  l.gaits = {{"crawl_forward", "forward", 20, 10, 40}, {"spin_clockwise", "turn", 16, 8.5, 30}};
  for (int i = 0; i < kProtocolServos; ++i) {
    l.min_angle_deg[i] = -30.0 - i;
    l.max_angle_deg[i] = 30.0 - 2.5 * i;
  }
  l.max_jog_deg = 10;
  l.max_cycles = 100000;
  return l;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool servo_ok(int s) { return s >= 1 && s <= kProtocolServos; }

// What the daemon may rely on for each command the parser lets through.
void check_in_limits(const Command& c, const ProtocolLimits& l) {
  const std::string kind = command_name(c.kind);
  switch (c.kind) {
    case CommandKind::walk: {
      const GaitInfo* g = nullptr;
      for (const GaitInfo& k : l.gaits) {
        if (k.name == c.gait) g = &k;
      }
      FUZZ_CHECK(g != nullptr, "walk of unknown gait " + c.gait);
      if (c.period_s) {
        FUZZ_CHECK(std::isfinite(*c.period_s) && *c.period_s >= g->min_period_s && *c.period_s <= g->max_period_s,
                   "walk period " + num(*c.period_s));
      }
      if (c.cycles) FUZZ_CHECK(*c.cycles >= 1 && *c.cycles <= l.max_cycles, "cycles " + std::to_string(*c.cycles));
      break;
    }
    case CommandKind::jog:
      FUZZ_CHECK(servo_ok(c.servo), "jog servo " + std::to_string(c.servo));
      FUZZ_CHECK(std::isfinite(c.angle_deg) && std::fabs(c.angle_deg) <= l.max_jog_deg, "jog " + num(c.angle_deg));
      break;
    case CommandKind::set:
      FUZZ_CHECK(servo_ok(c.servo), "set servo " + std::to_string(c.servo));
      FUZZ_CHECK(std::isfinite(c.angle_deg) && c.angle_deg >= l.min_angle_deg[c.servo - 1] &&
                     c.angle_deg <= l.max_angle_deg[c.servo - 1],
                 "set " + num(c.angle_deg) + " deg on servo " + std::to_string(c.servo));
      break;
    case CommandKind::period:
      FUZZ_CHECK(c.period_s && std::isfinite(*c.period_s) && *c.period_s > 0, "period");
      break;
    case CommandKind::relax:
    case CommandKind::hold:
    case CommandKind::calib_zero: FUZZ_CHECK(servo_ok(c.servo), kind + " servo " + std::to_string(c.servo)); break;
    case CommandKind::help:
    case CommandKind::gaits: FUZZ_CHECK(false, kind + " reached the handler"); break;
    default: break;
  }
}

class CheckingHandler final : public CommandHandler {
 public:
  ProtocolLimits limits() override { return limits_; }
  Reply execute(const Command& c) override {
    check_in_limits(c, limits_);
    ++executed;
    // Line breaks in a reply: handle_request must still answer one line.
    return Reply{c.servo % 2 == 0, c.servo == 3 ? "" : "done\nsecond line\r"};
  }

  const ProtocolLimits limits_ = make_limits();
  int executed = 0;
};

// The request line a client would send for c.
std::string canonical(const Command& c) {
  std::string s = command_name(c.kind);
  switch (c.kind) {
    case CommandKind::walk:
      s += " " + c.gait;
      if (c.period_s) s += " period " + num(*c.period_s);
      if (c.cycles) s += " cycles " + std::to_string(*c.cycles);
      break;
    case CommandKind::jog:
    case CommandKind::set: s += " " + std::to_string(c.servo) + " " + num(c.angle_deg); break;
    case CommandKind::period: s += " " + num(*c.period_s); break;
    case CommandKind::relax:
    case CommandKind::hold:
    case CommandKind::calib_zero: s += " " + std::to_string(c.servo); break;
    case CommandKind::calib_trim: s += " " + num(c.angle_deg); break;
    case CommandKind::drive:
      s += " " + num(c.drive_v) + " " + num(c.drive_w);  // as fractions (drive_text is cut for show)
      if (c.period_s) s += " period " + num(*c.period_s);
      break;
    default: break;
  }
  return s;
}

bool same(const Command& a, const Command& b) {
  return a.kind == b.kind && a.gait == b.gait && a.period_s == b.period_s && a.cycles == b.cycles &&
         a.servo == b.servo && a.angle_deg == b.angle_deg && a.drive_v == b.drive_v && a.drive_w == b.drive_w;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  CheckingHandler handler;
  const std::string reply = handle_request(line, handler);
  FUZZ_CHECK(reply.find_first_of("\r\n") == std::string::npos, "reply spans lines: " + reply);
  FUZZ_CHECK(reply == "OK" || reply.rfind("OK ", 0) == 0 || reply.rfind("ERR ", 0) == 0, "reply: " + reply);

  const ParseResult parsed = parse_command(line, handler.limits_);
  if (!parsed.ok) {
    FUZZ_CHECK(handler.executed == 0, "a rejected request reached the handler");
    FUZZ_CHECK(reply == "ERR " + parsed.error, "reply " + reply + " vs error " + parsed.error);
    return 0;
  }
  const bool local = parsed.command.kind == CommandKind::help || parsed.command.kind == CommandKind::gaits;
  FUZZ_CHECK(handler.executed == (local ? 0 : 1), "executed " + std::to_string(handler.executed) + " times");
  std::string_view body = line;
  if (!body.empty() && body.back() == '\r') body.remove_suffix(1);
  for (char ch : body) {
    const unsigned char u = static_cast<unsigned char>(ch);
    FUZZ_CHECK((u >= 0x20 && u < 0x7f) || u == '\t', "accepted a request with byte " + std::to_string(u));
  }
  // Accepted => the same command written out the way a client writes it parses back equal.
  const std::string again = canonical(parsed.command);
  const ParseResult reparsed = parse_command(again, handler.limits_);
  FUZZ_CHECK(reparsed.ok && same(reparsed.command, parsed.command), "round trip of '" + again + "': " + reparsed.error);
  return 0;
}
