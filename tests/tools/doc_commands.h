// The crawl6ctl command lines of docs/calibration.md, for the tests that run them.
#pragma once

#include "tests/support/source_tree.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace crawl6::test {

// Lines starting "crawl6ctl " inside ```sh blocks, split into words without the program name
// (a trailing "# ..." dropped). Throws when the guide cannot be read.
inline std::vector<std::vector<std::string>> documented_commands() {
  const std::string path = source_dir() + "/docs/calibration.md";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<std::vector<std::string>> cmds;
  bool in_block = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("```", 0) == 0) {
      in_block = !in_block && line == "```sh";
      continue;
    }
    if (!in_block || line.rfind("crawl6ctl ", 0) != 0) continue;
    line = line.substr(0, line.find('#'));
    std::istringstream words(line.substr(std::string("crawl6ctl ").size()));
    std::vector<std::string> args;
    for (std::string w; words >> w;) args.push_back(w);
    cmds.push_back(args);
  }
  return cmds;
}

inline bool has_word(const std::vector<std::string>& args, const std::string& word) {
  for (const std::string& a : args) {
    if (a == word) return true;
  }
  return false;
}

inline std::string joined(const std::vector<std::string>& args) {
  std::string s = "crawl6ctl";
  for (const std::string& a : args) s += " " + a;
  return s;
}

}  // namespace crawl6::test
