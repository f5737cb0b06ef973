// The journal of evaluated candidates: one line per evaluation, keyed by grid size and the exact
// bits of the free-parameter vector, so a restarted run replays them and continues identically.
#pragma once

#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tools/design/evaluate.h"

namespace crawl6::tools::design {

class Journal {
 public:
  // Opens `path`. resume = false: the file must not exist. resume = true: an existing file must
  // carry `identity` (else std::runtime_error naming both); its complete lines are loaded and an
  // incomplete last line (a run killed while writing) is cut off.
  Journal(const std::string& path, const std::string& identity, bool resume);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  bool find(int n, const std::vector<double>& x, Metrics* m) const;
  // Appends and flushes (fsync) one entry.
  void add(int n, const std::vector<double>& x, const Metrics& m);
  size_t loaded() const { return loaded_; }

  static std::string key(int n, const std::vector<double>& x);

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  std::map<std::string, Metrics> entries_;
  size_t loaded_ = 0;
};

}  // namespace crawl6::tools::design
