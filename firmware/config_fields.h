// Checked reads of TOML keys for the daemon's config and calibration files (start-up only).
#pragma once

#define TOML_HEADER_ONLY 1
#include <toml++/toml.h>

#include <cstdint>
#include <initializer_list>
#include <set>
#include <string>
#include <string_view>

#include "firmware/config.h"
#include "firmware/config_schema.h"

namespace crawl6::firmware::config_fields {

// Parses a whole document; a syntax error becomes ConfigError "file:line:col: message".
toml::table parse_document(std::string_view text, const std::string& file);

// Config and calibration files are a few KiB; anything near this is not one.
constexpr std::size_t kMaxFileBytes = 1 << 20;

// Reads text of a regular file of at most kMaxFileBytes; ConfigError naming the file when it
// cannot be opened or read, is not a regular file (a FIFO would block start-up, /dev/zero
// never ends) or is larger.
std::string read_file(const std::string& path);

// One TOML table being read. Every getter records the key as known, so finish() can reject
// the keys nobody asked for (a typo such as `rate_hx` must not silently fall back to a default).
// Errors throw ConfigError formatted "<file>: <prefix><key>: <what>".
class Section {
 public:
  // `table` may be null: a missing section reads as all defaults (required keys still fail).
  Section(const toml::table* table, std::string file, std::string prefix);

  bool present() const { return table_ != nullptr; }
  bool has(const char* key) const;

  // Numbers accept TOML integers and floats; nan/inf are out of every range.
  double number(const char* key, double lo, double hi, double def);
  double required_number(const char* key, double lo, double hi);
  // Any finite number (range checked elsewhere, e.g. by servo_map's validate()).
  double required_finite(const char* key);
  std::int64_t integer(const char* key, std::int64_t lo, std::int64_t hi, std::int64_t def);
  std::int64_t required_integer(const char* key, std::int64_t lo, std::int64_t hi);
  bool boolean(const char* key, bool def);
  std::string string(const char* key, const std::string& def);
  std::string required_string(const char* key);
  // A string from a fixed set, e.g. active_level = "low" | "high".
  std::string choice(const char* key, std::initializer_list<const char*> allowed, const char* def);
  // The same reads driven by the schema: key leaf, range and default from `p`.
  double number(const schema::Param& p) { return number(schema::leaf(p), p.lo, p.hi, p.def); }
  std::int64_t integer(const schema::Param& p) {
    return integer(schema::leaf(p), static_cast<std::int64_t>(p.lo), static_cast<std::int64_t>(p.hi),
                   static_cast<std::int64_t>(p.def));
  }
  bool boolean(const schema::Param& p) { return boolean(schema::leaf(p), p.def != 0); }
  std::string string(const schema::Param& p) { return string(schema::leaf(p), p.text_def); }
  std::string choice(const schema::Param& p);
  // Sub-table (null-backed Section when absent); a non-table value is an error.
  Section table(const char* key);
  // The node itself, marked known (for arrays of tables); null when absent.
  const toml::node* raw(const char* key);

  // Throws for the first key in the table that no getter asked for.
  void finish() const;

  [[noreturn]] void fail(const char* key, const std::string& what) const;
  std::string where(const char* key) const;

 private:
  const toml::node* find(const char* key);

  const toml::table* table_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> known_;
};

// Text for messages: up to 12 significant digits, no exponent below 1e12 ("25000000", "0.5").
std::string format_number(double v);
// Shortest text that reads back to the same double, always a TOML float ("1500.0", "1e-05").
std::string format_round_trip(double v);

}  // namespace crawl6::firmware::config_fields
