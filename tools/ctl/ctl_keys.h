// Interactive jog mode, pure parts: terminal key decoding and what each key asks the daemon.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace crawl6::ctl {

enum class KeyKind { up, down, left, right, character, escape, interrupt, unknown };

struct Key {
  KeyKind kind = KeyKind::unknown;
  char ch = 0;  // KeyKind::character only
  bool operator==(const Key& o) const { return kind == o.kind && ch == o.ch; }
};

// Decodes and removes complete keys from the front of `pending` (bytes read from a raw
// terminal): arrows as ESC [ A..D or ESC O A..D (also with modifiers, ESC [ 1 ; 5 A),
// Ctrl-C as interrupt, other CSI sequences as unknown. An escape sequence cut off at the end
// stays in `pending` for the next read, unless `flush` (no more bytes came within the key
// timeout): then a lone ESC is the Escape key and a partial sequence is unknown.
std::vector<Key> parse_keys(std::string& pending, bool flush);

// The jog cursor: which servo the arrows move and by how much.
struct JogState {
  int servo = 1;          // 1..6
  double step_deg = 1.0;  // one of kJogSteps
  std::array<bool, 6> relaxed{};  // as the daemon last reported (status "relaxed")
};

constexpr double kJogSteps[] = {0.1, 0.5, 1.0, 2.0, 5.0};

struct KeyAction {
  enum class Kind { none, request, quit, help } kind = Kind::none;
  std::string line;  // request: the protocol line to send
  std::string note;  // what changed, for the status line ("servo 4", "step 2 deg")
};

// Up/Down jog the selected servo by +-step, Left/Right or 1..6 select the servo, +/- change
// the step, r = relax the selected servo or, when it is relaxed, hold it again, z = calib zero,
// w = calib save (write), s = stand, o = off, h/? = help, q/Esc/Ctrl-C = quit. Unlisted keys
// do nothing.
KeyAction interpret_key(const Key& key, JogState& state);

// The help line interactive mode prints (also shown by `crawl6ctl interactive --help`).
const char* interactive_keys_help();

}  // namespace crawl6::ctl
