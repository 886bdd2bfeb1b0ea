// Files for the tests: a fresh folder under the system's temporary directory, a file's text.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace wetsep::test {

// An empty folder wetsep_<name>_<pid> under the temporary directory (removed first if it is
// there): each test runs in its own process under ctest, so tests running at once never share one.
inline std::filesystem::path temp_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("wetsep_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The whole content of a file, byte for byte; "" if it cannot be read.
inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A CSV table as text: its header's names and its rows' cells (empty lines skipped).
struct CsvTable {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
};

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// The table in `path` (empty if it cannot be read).
inline CsvTable read_csv(const std::filesystem::path& path) {
  CsvTable t;
  std::ifstream f(path);
  std::string line;
  if (std::getline(f, line)) t.head = split_csv_line(line);
  while (std::getline(f, line))
    if (!line.empty()) t.rows.push_back(split_csv_line(line));
  return t;
}

}  // namespace wetsep::test
