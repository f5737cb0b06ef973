// Control protocol parser and reply formatting; every rejection is one line naming the problem.
#include "firmware/control_protocol.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace crawl6::firmware::control {

namespace {

struct Usage {
  CommandKind kind;
  const char* name;
  const char* usage;
};

constexpr Usage kUsages[] = {
    {CommandKind::status, "status", "status"},
    {CommandKind::gaits, "gaits", "gaits"},
    {CommandKind::walk, "walk", "walk GAIT [period S] [cycles N]"},
    {CommandKind::stop, "stop", "stop"},
    {CommandKind::drive, "drive", "drive V W [period S]"},
    {CommandKind::stand, "stand", "stand"},
    {CommandKind::off, "off", "off"},
    {CommandKind::reset, "reset", "reset"},
    {CommandKind::jog, "jog", "jog SERVO DELTA_DEG"},
    {CommandKind::set, "set", "set SERVO DEG"},
    {CommandKind::period, "period", "period S"},
    {CommandKind::relax, "relax", "relax SERVO"},
    {CommandKind::hold, "hold", "hold SERVO"},
    {CommandKind::calib_zero, "calib zero", "calib zero SERVO"},
    {CommandKind::calib_trim, "calib trim", "calib trim DEG"},
    {CommandKind::calib_show, "calib show", "calib show"},
    {CommandKind::calib_save, "calib save", "calib save"},
    {CommandKind::calib_load, "calib load", "calib load"},
    {CommandKind::help, "help", "help"},
};

const Usage& usage_of(CommandKind k) {
  for (const Usage& u : kUsages) {
    if (u.kind == k) return u;
  }
  return kUsages[0];
}

// Thrown inside the parser only; parse_command turns it into ParseResult.error.
struct Reject {
  std::string text;
};

[[noreturn]] void reject(const std::string& text) { throw Reject{text}; }

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

// A token as typed, cut to what a one-line message can carry.
std::string typed(std::string_view token) {
  return std::string(token.substr(0, 40)) + (token.size() > 40 ? "..." : "");
}

// Tokens are printable ASCII by the time they are shown (checked first).
std::string show(std::string_view token) { return "'" + typed(token) + "'"; }

enum class NumberParse { ok, not_a_number, out_of_range };

// Plain decimal only: digits, one optional sign, one optional point, optional exponent.
// Rejects what strtod would also take (inf, nan, hex floats) so "set 1 nan" is an error.
// Any length: the line limit bounds it, and 40 zeros are still a number. A value beyond a
// double's range is out of range; one that underflows is the (tiny or zero) value it rounds to.
NumberParse parse_decimal(std::string_view t, double* out) {
  if (t.empty()) return NumberParse::not_a_number;
  for (char c : t) {
    if (!((c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')) {
      return NumberParse::not_a_number;
    }
  }
  const std::string s(t);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return NumberParse::not_a_number;
  if (!std::isfinite(v)) return NumberParse::out_of_range;
  *out = v;
  return NumberParse::ok;
}

// Digits only; a value past 64 bits saturates, so the caller's range check names it as typed.
bool parse_unsigned(std::string_view t, std::uint64_t* out) {
  if (t.empty()) return false;
  std::uint64_t v = 0;
  auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (res.ptr != t.data() + t.size()) return false;
  if (res.ec == std::errc::result_out_of_range) v = UINT64_MAX;
  else if (res.ec != std::errc()) return false;
  *out = v;
  return true;
}

class Parser {
 public:
  Parser(const std::vector<std::string_view>& tokens, CommandKind kind, std::size_t first,
         const ProtocolLimits& limits)
      : tokens_(tokens), next_(first), limits_(limits), u_(usage_of(kind)) {
    cmd_.kind = kind;
  }

  [[noreturn]] void fail(const std::string& what) const { reject(std::string(u_.name) + ": " + what); }
  [[noreturn]] void fail_usage(const std::string& what) const {
    fail(what + " (usage: " + u_.usage + ")");
  }

  std::string_view take(const char* what) {
    if (next_ >= tokens_.size()) fail_usage(std::string("missing ") + what);
    return tokens_[next_++];
  }
  bool more() const { return next_ < tokens_.size(); }
  void end() {
    if (more()) fail_usage("unexpected argument " + show(tokens_[next_]));
  }

  int servo() {
    const std::string_view t = take("SERVO");
    std::uint64_t v = 0;
    if (!parse_unsigned(t, &v)) fail("servo " + show(t) + " is not an integer in [1, 6]");
    if (v < 1 || v > kProtocolServos) {
      fail("servo " + typed(t) + " is outside [1, " + std::to_string(kProtocolServos) + "]");
    }
    return static_cast<int>(v);
  }

  // The value and its token as typed: range messages show the token, since a value just past
  // a bound (60.0000001) printed with a few digits would read as the bound itself.
  struct Number {
    double value;
    std::string text;
  };
  Number number(const char* what) {
    const std::string_view t = take(what);
    double v = 0;
    switch (parse_decimal(t, &v)) {
      case NumberParse::ok: break;
      case NumberParse::not_a_number: fail(std::string(what) + " " + show(t) + " is not a number");
      case NumberParse::out_of_range: fail(std::string(what) + " " + typed(t) + " is out of range (too large for a number)");
    }
    return {v, typed(t)};
  }

  Command& cmd() { return cmd_; }
  const ProtocolLimits& limits() const { return limits_; }

 private:
  const std::vector<std::string_view>& tokens_;
  std::size_t next_;
  const ProtocolLimits& limits_;
  const Usage& u_;
  Command cmd_;
};

void parse_walk(Parser& p) {
  const std::string_view name = p.take("GAIT");
  const GaitInfo* gait = nullptr;
  std::string known;
  for (const GaitInfo& g : p.limits().gaits) {
    if (g.name == name) gait = &g;
    known += (known.empty() ? "" : ", ") + g.name;
  }
  if (!gait) p.fail("unknown gait " + show(name) + " (known: " + (known.empty() ? "none" : known) + ")");
  Command& c = p.cmd();
  c.gait = gait->name;
  while (p.more()) {
    const std::string_view opt = p.take("option");
    if (opt == "period") {
      if (c.period_s) p.fail("period given twice");
      const auto [v, text] = p.number("period");
      if (!(v >= gait->min_period_s && v <= gait->max_period_s)) {
        p.fail("period " + text + " is outside [" + format_value(gait->min_period_s) + ", " +
               format_value(gait->max_period_s) + "] s for gait " + gait->name);
      }
      c.period_s = v;
    } else if (opt == "cycles") {
      if (c.cycles) p.fail("cycles given twice");
      const std::string_view t = p.take("cycles N");
      std::uint64_t v = 0;
      if (!parse_unsigned(t, &v)) p.fail("cycles " + show(t) + " is not a positive integer");
      if (v < 1 || v > p.limits().max_cycles) {
        p.fail("cycles " + typed(t) + " is outside [1, " + std::to_string(p.limits().max_cycles) + "]");
      }
      c.cycles = static_cast<std::uint32_t>(v);
    } else {
      p.fail_usage("unknown option " + show(opt));
    }
  }
}

void parse_jog(Parser& p) {
  Command& c = p.cmd();
  c.servo = p.servo();
  const auto [delta_deg, text] = p.number("DELTA_DEG");
  c.angle_deg = delta_deg;
  const double m = p.limits().max_jog_deg;
  if (std::fabs(c.angle_deg) > m) {
    p.fail("delta " + text + " is outside [" + format_value(-m) + ", " + format_value(m) +
           "] deg");
  }
  p.end();
}

void parse_set(Parser& p) {
  Command& c = p.cmd();
  c.servo = p.servo();
  const auto [angle_deg, text] = p.number("DEG");
  c.angle_deg = angle_deg;
  const double lo = p.limits().min_angle_deg[c.servo - 1];
  const double hi = p.limits().max_angle_deg[c.servo - 1];
  if (!(c.angle_deg >= lo && c.angle_deg <= hi)) {
    p.fail("angle " + text + " is outside [" + format_value(lo) + ", " + format_value(hi) +
           "] deg for servo " + std::to_string(c.servo));
  }
  p.end();
}

// One drive axis: a fraction of the maximum, or a value with one of `units` (factor to the
// axis's base unit), converted to the fraction of `max`.
struct AxisUnit {
  const char* suffix;
  double to_base;  // value x to_base = base unit (m/s or deg/s)
};

double drive_axis(Parser& p, const char* what, const char* base, const AxisUnit* units, std::size_t n_units,
                  double max, std::string* typed_out) {
  const std::string_view t = p.take(what);
  *typed_out += (typed_out->empty() ? "" : " ") + typed(t);
  std::string_view digits = t;
  const AxisUnit* unit = nullptr;
  for (std::size_t i = 0; i < n_units; ++i) {
    const std::string_view suf = units[i].suffix;
    if (t.size() > suf.size() && t.substr(t.size() - suf.size()) == suf) {
      unit = &units[i];
      digits = t.substr(0, t.size() - suf.size());
      break;
    }
  }
  std::string allowed = std::string("a fraction of the maximum in [-1, 1] or a ") + (base[0] == 'm' ? "speed" : "turn rate") +
                        " in";
  for (std::size_t i = 0; i < n_units; ++i) allowed += std::string(i ? ", " : " ") + units[i].suffix;
  double v = 0;
  if (parse_decimal(digits, &v) != NumberParse::ok) p.fail(std::string(what) + " " + show(t) + " is not " + allowed);
  if (!unit) {
    if (!(std::fabs(v) <= 1.0)) p.fail(std::string(what) + " " + typed(t) + " is outside [-1, 1] (fraction of the maximum)");
    return v;
  }
  const double base_value = v * unit->to_base;
  if (base_value == 0) return 0.0;
  if (!(max > 0)) p.fail(std::string(what) + " " + typed(t) + ": no drive gait of this build moves on that axis (only 0)");
  if (!(std::fabs(base_value) <= max * (1 + 1e-12))) {
    p.fail(std::string(what) + " " + typed(t) + " is outside [" + format_value(-max / unit->to_base) + ", " +
           format_value(max / unit->to_base) + "] " + unit->suffix + " (the fastest drive gait at its default period)");
  }
  return std::clamp(base_value / max, -1.0, 1.0);
}

void parse_drive(Parser& p) {
  static constexpr AxisUnit kSpeed[] = {{"mm/s", 1e-3}, {"cm/s", 1e-2}, {"m/s", 1.0}};
  static constexpr AxisUnit kTurn[] = {{"deg/s", 1.0}, {"rad/s", 180.0 / 3.14159265358979323846}};
  Command& c = p.cmd();
  c.drive_v = drive_axis(p, "V", "m/s", kSpeed, 3, p.limits().drive_max_speed_m_s, &c.drive_text);
  c.drive_w = drive_axis(p, "W", "deg/s", kTurn, 2, p.limits().drive_max_turn_deg_s, &c.drive_text);
  while (p.more()) {
    const std::string_view opt = p.take("option");
    if (opt != "period") p.fail_usage("unknown option " + show(opt));
    if (c.period_s) p.fail("period given twice");
    const auto [v, text] = p.number("period");
    if (!(v > 0)) p.fail("period " + text + " must be > 0 s");
    c.period_s = v;  // the chosen gait's own range is checked by the daemon
  }
}

// The range depends on the gait being walked, which only the daemon knows.
void parse_period(Parser& p) {
  Command& c = p.cmd();
  const auto [v, text] = p.number("period");
  if (!(v > 0)) p.fail("period " + text + " must be > 0 s");
  c.period_s = v;
  p.end();
}

Command parse_tokens(const std::vector<std::string_view>& tokens, const ProtocolLimits& limits) {
  const std::string_view word = tokens[0];
  if (word == "calib") {
    if (tokens.size() < 2) reject("calib: missing subcommand (usage: calib zero SERVO | calib trim DEG | calib show | calib save | calib load)");
    const std::string_view sub = tokens[1];
    CommandKind k;
    if (sub == "zero") k = CommandKind::calib_zero;
    else if (sub == "trim") k = CommandKind::calib_trim;
    else if (sub == "show") k = CommandKind::calib_show;
    else if (sub == "save") k = CommandKind::calib_save;
    else if (sub == "load") k = CommandKind::calib_load;
    else reject("calib: unknown subcommand " + show(sub) + " (zero, trim, show, save, load)");
    Parser p(tokens, k, 2, limits);
    if (k == CommandKind::calib_zero) p.cmd().servo = p.servo();
    if (k == CommandKind::calib_trim) {
      const auto [v, text] = p.number("DEG");
      const double m = limits.max_heading_trim_deg;
      if (!(std::fabs(v) <= m)) {
        p.fail("heading_trim_deg_per_cycle " + text + " is outside [" + format_value(-m) + ", " + format_value(m) +
               "] deg per cycle");
      }
      p.cmd().angle_deg = v;
    }
    p.end();
    return p.cmd();
  }
  for (const Usage& u : kUsages) {
    if (word != u.name) continue;
    Parser p(tokens, u.kind, 1, limits);
    switch (u.kind) {
      case CommandKind::walk: parse_walk(p); break;
      case CommandKind::jog: parse_jog(p); break;
      case CommandKind::set: parse_set(p); break;
      case CommandKind::period: parse_period(p); break;
      case CommandKind::drive: parse_drive(p); break;
      case CommandKind::relax:
      case CommandKind::hold:
        p.cmd().servo = p.servo();
        p.end();
        break;
      default: p.end(); break;
    }
    return p.cmd();
  }
  reject("unknown command " + show(word) + " (try help)");
}

}  // namespace

const char* command_name(CommandKind kind) { return usage_of(kind).name; }

std::string format_value(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return buf;
}

ParseResult parse_command(std::string_view line, const ProtocolLimits& limits) {
  ParseResult r;
  try {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    for (std::size_t i = 0; i < line.size(); ++i) {
      const unsigned char c = static_cast<unsigned char>(line[i]);
      if ((c < 0x20 && c != '\t') || c >= 0x7f) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "request contains byte 0x%02x at column %zu (printable ASCII only)", c,
                      i + 1);
        reject(buf);
      }
    }
    const std::vector<std::string_view> tokens = split(line);
    if (tokens.empty()) reject("empty request (try help)");
    r.command = parse_tokens(tokens, limits);
    r.ok = true;
  } catch (const Reject& e) {
    r.error = e.text;
  }
  return r;
}

std::string help_text() {
  std::string s = "commands:";
  bool first = true;
  for (const Usage& u : kUsages) {
    s += first ? " " : " | ";
    s += u.usage;
    first = false;
  }
  return s;
}

bool is_urgent_request(std::string_view line) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!line.empty() && blank(line.front())) line.remove_prefix(1);
  while (!line.empty() && blank(line.back())) line.remove_suffix(1);
  return line == "stop" || line == "off" || line == "drive 0 0";
}

std::string line_too_long_reply(std::size_t max_line_bytes) {
  return "ERR request longer than " + std::to_string(max_line_bytes) + " bytes (discarded)";
}

std::string handle_request(std::string_view line, CommandHandler& handler) {
  const ProtocolLimits limits = handler.limits();
  const ParseResult parsed = parse_command(line, limits);
  if (!parsed.ok) return "ERR " + parsed.error;
  switch (parsed.command.kind) {
    case CommandKind::help: return "OK " + help_text();
    case CommandKind::gaits: return "OK " + format_gaits_json(limits.gaits);
    default: break;
  }
  Reply reply = handler.execute(parsed.command);
  // A reply is one line by contract; a stray newline from a handler must not break framing.
  for (char& c : reply.text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  if (reply.ok) return reply.text.empty() ? "OK" : "OK " + reply.text;
  return std::string("ERR ") + command_name(parsed.command.kind) + ": " + reply.text;
}

std::string format_status_json(const StatusSnapshot& s) {
  nlohmann::json j;
  j["state"] = s.state;
  j["stage"] = s.stage;
  j["gait"] = s.gait;
  j["next_gait"] = s.next_gait;
  j["period_s"] = s.period_s;
  j["period_target_s"] = s.period_target_s;
  j["phase"] = s.phase;
  j["cycle"] = s.cycle;
  j["cycles_target"] = s.cycles_target ? nlohmann::json(*s.cycles_target) : nlohmann::json(nullptr);
  j["drive"] = {{"active", s.drive.active},
                {"gait", s.drive.gait},
                {"v", s.drive.v},
                {"w", s.drive.w},
                {"deadman_s", s.drive.deadman_s},
                {"deadman_remaining_s", s.drive.deadman_remaining_s},
                {"deadman_stops", s.drive.deadman_stops}};
  j["commanded_deg"] = s.commanded_deg;
  j["relaxed"] = s.relaxed;
  j["outputs_on"] = s.outputs_on;
  j["estop_active"] = s.estop_active;
  j["bus_failures"] = s.bus_failures;
  j["loop"] = {{"rate_hz", s.loop.rate_hz},
               {"period_error_p50_us", s.loop.period_error_p50_us},
               {"period_error_p99_us", s.loop.period_error_p99_us},
               {"period_error_max_us", s.loop.period_error_max_us},
               {"ticks", s.loop.ticks},
               {"overruns", s.loop.overruns}};
  if (s.loop.compute_measured) {
    j["loop"]["compute_p50_us"] = s.loop.compute_p50_us;
    j["loop"]["compute_p99_us"] = s.loop.compute_p99_us;
    j["loop"]["compute_max_us"] = s.loop.compute_max_us;
  }
  j["faults"] = s.faults;
  j["shutdown_reason"] = s.shutdown_reason;
  // Replace invalid UTF-8 rather than throw: fault text may carry device strings.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string format_gaits_json(const std::vector<GaitInfo>& gaits) {
  nlohmann::json arr = nlohmann::json::array();
  for (const GaitInfo& g : gaits) {
    arr.push_back({{"name", g.name},
                   {"description", g.description},
                   {"default_period_s", g.default_period_s},
                   {"min_period_s", g.min_period_s},
                   {"max_period_s", g.max_period_s},
                   {"step_m", {g.step_x_m, g.step_y_m}},
                   {"rotation_deg", g.rotation_deg},
                   {"drive", g.drive}});
  }
  return nlohmann::json{{"gaits", arr}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace crawl6::firmware::control
