// Key decoding for raw terminals (VT100/xterm sequences) and the interactive jog key map.
#include "tools/ctl/ctl_keys.h"

#include <cstdio>

namespace crawl6::ctl {

namespace {

constexpr char kEsc = '\x1b';
constexpr char kCtrlC = '\x03';

KeyKind arrow(char final_byte) {
  switch (final_byte) {
    case 'A': return KeyKind::up;
    case 'B': return KeyKind::down;
    case 'C': return KeyKind::right;
    case 'D': return KeyKind::left;
    default: return KeyKind::unknown;
  }
}

std::string format_deg(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::vector<Key> parse_keys(std::string& pending, bool flush) {
  std::vector<Key> keys;
  std::size_t i = 0;
  while (i < pending.size()) {
    const char c = pending[i];
    if (c != kEsc) {
      keys.push_back(c == kCtrlC ? Key{KeyKind::interrupt, 0} : Key{KeyKind::character, c});
      ++i;
      continue;
    }
    if (i + 1 >= pending.size()) {
      if (!flush) break;  // maybe the start of a sequence still in flight
      keys.push_back({KeyKind::escape, 0});
      ++i;
      continue;
    }
    const char intro = pending[i + 1];
    if (intro == 'O') {  // SS3: application cursor mode arrows
      if (i + 2 >= pending.size()) {
        if (!flush) break;
        keys.push_back({KeyKind::unknown, 0});
        i = pending.size();
        continue;
      }
      keys.push_back({arrow(pending[i + 2]), 0});
      i += 3;
      continue;
    }
    if (intro != '[') {  // ESC then an ordinary key: Escape, and the key after it on its own
      keys.push_back({KeyKind::escape, 0});
      ++i;
      continue;
    }
    // CSI: parameter/intermediate bytes 0x20..0x3F, then one final byte 0x40..0x7E.
    std::size_t j = i + 2;
    while (j < pending.size() && pending[j] >= 0x20 && pending[j] <= 0x3f) ++j;
    if (j >= pending.size()) {
      if (!flush) break;
      keys.push_back({KeyKind::unknown, 0});
      i = pending.size();
      continue;
    }
    const char final_byte = pending[j];
    keys.push_back({(final_byte >= 0x40 && final_byte <= 0x7e) ? arrow(final_byte) : KeyKind::unknown, 0});
    i = j + 1;
  }
  pending.erase(0, i);
  return keys;
}

KeyAction interpret_key(const Key& key, JogState& st) {
  KeyAction a;
  const int servos = 6;
  auto select = [&](int servo) {
    st.servo = servo;
    a.note = "servo " + std::to_string(servo);
  };
  auto step = [&](int dir) {
    constexpr int n = static_cast<int>(sizeof kJogSteps / sizeof kJogSteps[0]);
    int k = 0;
    while (k < n - 1 && kJogSteps[k] < st.step_deg) ++k;
    k += dir;
    if (k < 0) k = 0;
    if (k > n - 1) k = n - 1;
    st.step_deg = kJogSteps[k];
    a.note = "step " + format_deg(st.step_deg) + " deg";
  };
  auto request = [&](std::string line) {
    a.kind = KeyAction::Kind::request;
    a.line = std::move(line);
  };
  switch (key.kind) {
    case KeyKind::up: request("jog " + std::to_string(st.servo) + " " + format_deg(st.step_deg)); break;
    case KeyKind::down: request("jog " + std::to_string(st.servo) + " " + format_deg(-st.step_deg)); break;
    case KeyKind::left: select(st.servo == 1 ? servos : st.servo - 1); break;
    case KeyKind::right: select(st.servo == servos ? 1 : st.servo + 1); break;
    case KeyKind::escape:
    case KeyKind::interrupt: a.kind = KeyAction::Kind::quit; break;
    case KeyKind::unknown: break;
    case KeyKind::character:
      if (key.ch >= '1' && key.ch <= '0' + servos) select(key.ch - '0');
      else if (key.ch == '+' || key.ch == '=') step(+1);
      else if (key.ch == '-' || key.ch == '_') step(-1);
      else if (key.ch == 'r') request((st.relaxed[st.servo - 1] ? "hold " : "relax ") + std::to_string(st.servo));
      else if (key.ch == 'z') request("calib zero " + std::to_string(st.servo));
      else if (key.ch == 'w') request("calib save");
      else if (key.ch == 's') request("stand");
      else if (key.ch == 'o') request("off");
      else if (key.ch == 'h' || key.ch == '?') a.kind = KeyAction::Kind::help;
      else if (key.ch == 'q') a.kind = KeyAction::Kind::quit;
      break;
  }
  return a;
}

const char* interactive_keys_help() {
  return "Up/Down jog the selected servo by +-step, Left/Right or 1-6 select the servo, +/- change the "
         "step (0.1 0.5 1 2 5 deg), r = relax the selected servo (limp, the others hold) or hold it again "
         "(at its last commanded angle), z = calib zero (present pulse becomes the zero), w = calib save, "
         "s = stand (every servo holds again), o = off (all servos limp), h = help, q/Esc/Ctrl-C = quit";
}

}  // namespace crawl6::ctl
