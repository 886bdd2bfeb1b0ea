// Reading the reference data of ../shared/reference (or tests/data/, where a file was copied with
// its header so a test can run without ../shared).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace wetsep::test {

inline std::string reference_path(const std::string& name) {
  const std::string shared = std::string(WETSEP_SHARED_DIR) + "/reference/" + name;
  if (std::filesystem::exists(shared)) return shared;
  return std::string(WETSEP_TEST_DATA_DIR) + "/" + name;
}

// A CSV with '#' comment lines and a header row; cells as strings.
struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double num(std::size_t row, const std::string& name) const {
    return std::stod(rows[row][col(name)]);
  }
  // The row whose column `key` equals `value`.
  std::size_t find(const std::string& key, const std::string& value) const {
    const int c = col(key);
    for (std::size_t r = 0; r < rows.size(); ++r)
      if (rows[r][c] == value) return r;
    ADD_FAILURE() << "no row with " << key << " = " << value;
    return 0;
  }
};

inline Table read_table(const std::string& name) {
  const std::string path = reference_path(name);
  std::ifstream f(path);
  Table t;
  if (!f) {
    ADD_FAILURE() << "cannot open reference file " << path;
    return t;
  }
  std::string line;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
  };
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (t.columns.empty())
      t.columns = split(line);
    else
      t.rows.push_back(split(line));
  }
  return t;
}

}  // namespace wetsep::test
