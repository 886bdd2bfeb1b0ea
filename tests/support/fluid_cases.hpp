// The fluid validation cases (cases/validation/*.toml) as the tests run them: read from the
// repository, with a few keys changed (spacing, end time, ...), placed where the original is so
// that mesh paths resolve the same way.
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "wetsep/scene/case_file.hpp"

namespace wetsep::test {

inline std::string validation_case_path(const std::string& name) {
  return std::string(WETSEP_SOURCE_DIR) + "/cases/validation/" + name + ".toml";
}

// Load cases/validation/<name>.toml with `key = value` lines replaced (the key must be present,
// as `key = ...` at the start of a line, exactly once), and the file's [profiles.<profile>]
// laid over it when `profile` is not empty.
inline Scene load_validation_case(const std::string& name,
                                  const std::vector<std::pair<std::string, std::string>>& set = {},
                                  const std::string& profile = "") {
  const std::string path = validation_case_path(name);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  for (const auto& [key, value] : set) {
    const std::regex re("(^|\n)" + key + " = [^\n]*");
    std::smatch m;
    if (!std::regex_search(text, m, re)) {
      ADD_FAILURE() << path << ": no line '" << key << " = ...'";
      continue;
    }
    text = std::regex_replace(text, re, "$1" + key + " = " + value,
                              std::regex_constants::format_first_only);
  }
  return load_case_from_string(text, path, profile);
}

}  // namespace wetsep::test
