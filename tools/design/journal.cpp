// Append-only journal of crawl6-design evaluations (see journal.h).
#include "tools/design/journal.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace crawl6::tools::design {
namespace {
const char kMagic[] = "crawl6-design journal 1 identity=";
}

std::string Journal::key(int n, const std::vector<double>& x) {
  std::string k = std::to_string(n) + " ";
  char b[40];
  for (size_t i = 0; i < x.size(); ++i) {
    std::snprintf(b, sizeof b, "%s%a", i ? "," : "", x[i]);
    k += b;
  }
  return k;
}

Journal::Journal(const std::string& path, const std::string& identity, bool resume) : path_(path) {
  const std::string header = std::string(kMagic) + identity + "\n";
  std::ifstream in(path, std::ios::binary);
  if (in && !resume) throw std::runtime_error(path + ": journal exists; pass --resume to continue it, or remove it");
  size_t good_bytes = 0;
  if (in) {
    std::ostringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (text.compare(0, header.size(), header) != 0) {
      const std::string first = text.substr(0, text.find('\n'));
      throw std::runtime_error(path + ": journal was written with other settings (\"" + first + "\", these settings give identity=" +
                               identity + "); use another --journal or remove it");
    }
    size_t pos = header.size();
    good_bytes = pos;
    while (pos < text.size()) {
      const size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) break;  // cut off by a kill: dropped and rewritten
      const std::string line = text.substr(pos, nl - pos);
      const size_t s1 = line.find(' ');
      const size_t s2 = s1 == std::string::npos ? s1 : line.find(' ', s1 + 1);
      Metrics m;
      if (s2 == std::string::npos || !metrics_from_text(line.substr(s2 + 1), &m))
        throw std::runtime_error(path + ": malformed journal line at byte " + std::to_string(pos));
      entries_[line.substr(0, s2)] = m;
      ++loaded_;
      pos = nl + 1;
      good_bytes = pos;
    }
    in.close();
    if (::truncate(path.c_str(), static_cast<off_t>(good_bytes)) != 0)
      throw std::runtime_error(path + ": truncate: " + std::strerror(errno));
    f_ = std::fopen(path.c_str(), "ab");
  } else {
    f_ = std::fopen(path.c_str(), "wb");
    if (f_) std::fputs(header.c_str(), f_);
  }
  if (!f_) throw std::runtime_error(path + ": cannot open journal: " + std::strerror(errno));
  std::fflush(f_);
}

Journal::~Journal() {
  if (f_) std::fclose(f_);
}

bool Journal::find(int n, const std::vector<double>& x, Metrics* m) const {
  auto it = entries_.find(key(n, x));
  if (it == entries_.end()) return false;
  *m = it->second;
  return true;
}

void Journal::add(int n, const std::vector<double>& x, const Metrics& m) {
  const std::string k = key(n, x);
  const std::string line = k + " " + metrics_to_text(m) + "\n";
  if (std::fputs(line.c_str(), f_) < 0 || std::fflush(f_) != 0 || ::fsync(::fileno(f_)) != 0)
    throw std::runtime_error(path_ + ": journal write failed: " + std::strerror(errno));
  entries_[k] = m;
}

}  // namespace crawl6::tools::design
