// Checked reads of TOML keys: every error names file, key path and the allowed range.
#include "firmware/config_fields.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace crawl6::firmware::config_fields {

std::string format_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

std::string format_round_trip(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "1500" would read as an integer
  return s;
}

namespace {

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

// What a node holds, for "expected a number, got string" messages.
const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "nothing";
  }
}

}  // namespace

toml::table parse_document(std::string_view text, const std::string& file) {
  try {
    return toml::parse(text, std::string_view(file));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(file + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                      ": " + std::string(e.description()));
  }
}

std::string read_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; the type is checked before reading.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw ConfigError(path + ": cannot open for reading: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st{};
  if (::fstat(fd, &st) != 0) throw ConfigError(path + ": cannot stat: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISFIFO(st.st_mode)  ? "a FIFO"
                       : S_ISCHR(st.st_mode) ? "a character device"
                       : S_ISBLK(st.st_mode) ? "a block device"
                       : S_ISDIR(st.st_mode) ? "a directory"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "not a plain file";
    throw ConfigError(path + ": is " + kind + ", not a regular file");
  }
  const auto too_big = [&] {
    return ConfigError(path + ": is larger than " + std::to_string(kMaxFileBytes) +
                       " bytes, the limit for a config or calibration file");
  };
  if (st.st_size > static_cast<off_t>(kMaxFileBytes)) throw too_big();
  // Read to EOF but never past the cap: the file may grow while it is read.
  std::string text;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ConfigError(path + ": read error: " + std::strerror(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMaxFileBytes) throw too_big();
  }
  return text;
}

Section::Section(const toml::table* table, std::string file, std::string prefix)
    : table_(table), file_(std::move(file)), prefix_(std::move(prefix)) {}

std::string Section::where(const char* key) const { return file_ + ": " + prefix_ + key; }

void Section::fail(const char* key, const std::string& what) const {
  throw ConfigError(where(key) + ": " + what);
}

bool Section::has(const char* key) const { return table_ && table_->get(key) != nullptr; }

const toml::node* Section::find(const char* key) {
  known_.insert(key);
  return table_ ? table_->get(key) : nullptr;
}

const toml::node* Section::raw(const char* key) { return find(key); }

double Section::required_number(const char* key, double lo, double hi) {
  if (!has(key)) fail(key, "missing (required, allowed [" + format_number(lo) + ", " + format_number(hi) + "])");
  return number(key, lo, hi, lo);
}

double Section::number(const char* key, double lo, double hi, double def) {
  const toml::node* n = find(key);
  if (!n) return def;
  double v;
  if (auto i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else if (auto f = n->as_floating_point()) {
    v = f->get();
  } else {
    fail(key, std::string("expected a number in [") + format_number(lo) + ", " + format_number(hi) +
                  "], got " + type_name(*n));
  }
  if (!std::isfinite(v)) fail(key, format_number(v) + " is not a finite number");
  if (!(v >= lo && v <= hi)) {
    fail(key, format_number(v) + " is outside [" + format_number(lo) + ", " + format_number(hi) + "]");
  }
  return v;
}

double Section::required_finite(const char* key) {
  if (!has(key)) fail(key, "missing (required number)");
  const double big = std::numeric_limits<double>::max();
  const double v = number(key, -big, big, 0);
  return v;
}

std::int64_t Section::required_integer(const char* key, std::int64_t lo, std::int64_t hi) {
  if (!has(key)) {
    fail(key, "missing (required, allowed [" + std::to_string(lo) + ", " + std::to_string(hi) + "])");
  }
  return integer(key, lo, hi, lo);
}

std::int64_t Section::integer(const char* key, std::int64_t lo, std::int64_t hi, std::int64_t def) {
  const toml::node* n = find(key);
  if (!n) return def;
  auto i = n->as_integer();
  if (!i) {
    fail(key, std::string("expected an integer in [") + std::to_string(lo) + ", " + std::to_string(hi) +
                  "], got " + type_name(*n));
  }
  const std::int64_t v = i->get();
  if (v < lo || v > hi) {
    fail(key, std::to_string(v) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

bool Section::boolean(const char* key, bool def) {
  const toml::node* n = find(key);
  if (!n) return def;
  auto b = n->as_boolean();
  if (!b) fail(key, std::string("expected true or false, got ") + type_name(*n));
  return b->get();
}

std::string Section::string(const char* key, const std::string& def) {
  const toml::node* n = find(key);
  if (!n) return def;
  auto s = n->as_string();
  if (!s) fail(key, std::string("expected a string, got ") + type_name(*n));
  return s->get();
}

std::string Section::required_string(const char* key) {
  if (!has(key)) fail(key, "missing (required string)");
  return string(key, "");
}

std::string Section::choice(const char* key, std::initializer_list<const char*> allowed,
                            const char* def) {
  const std::string v = string(key, def);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += (list.empty() ? "" : ", ") + quoted(a);
  }
  fail(key, quoted(v) + " is not one of " + list);
}

std::string Section::choice(const schema::Param& p) {
  const char* key = schema::leaf(p);
  const std::string v = string(key, p.text_def);
  std::string list;
  std::string_view rest(p.choices);
  while (!rest.empty()) {
    const std::size_t bar = rest.find('|');
    const std::string_view one = rest.substr(0, bar);
    if (v == one) return v;
    list += (list.empty() ? "" : ", ") + quoted(std::string(one));
    rest = bar == std::string_view::npos ? std::string_view() : rest.substr(bar + 1);
  }
  fail(key, quoted(v) + " is not one of " + list);
}

Section Section::table(const char* key) {
  const toml::node* n = find(key);
  if (n && !n->is_table()) fail(key, std::string("expected a table, got ") + type_name(*n));
  return Section(n ? n->as_table() : nullptr, file_, prefix_ + key + ".");
}

void Section::finish() const {
  if (!table_) return;
  for (auto&& [k, v] : *table_) {
    const std::string name(k.str());
    if (known_.count(name) == 0) {
      throw ConfigError(file_ + ": " + prefix_ + name + ": unknown key (line " +
                        std::to_string(k.source().begin.line) + ")");
    }
  }
}

}  // namespace crawl6::firmware::config_fields
