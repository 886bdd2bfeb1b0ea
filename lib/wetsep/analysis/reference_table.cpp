#include "wetsep/analysis/reference_table.hpp"

#include <cstdlib>
#include <fstream>

#include "wetsep/core/error.hpp"

namespace wetsep::analysis {

namespace {

// Cells separated by commas; a cell in double quotes may hold commas, "" for a quote.
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

}  // namespace

std::size_t ReferenceTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw Error(path + ": no column '" + name + "'");
}

double ReferenceTable::number(std::size_t row, const std::string& name) const {
  const std::size_t c = column(name);
  const std::string& cell = rows.at(row)[c];
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || *end != '\0') {
    throw InputError(path, lines.at(row), static_cast<int>(c + 1), name,
                     "not a number: '" + cell + "'");
  }
  return v;
}

std::size_t ReferenceTable::find(const std::string& key, const std::string& value) const {
  const std::size_t c = column(key);
  for (std::size_t r = 0; r < rows.size(); ++r)
    if (rows[r][c] == value) return r;
  throw Error(path + ": no row with " + key + " = " + value);
}

ReferenceTable read_reference_table(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error("cannot open the reference table " + path);
  ReferenceTable t;
  t.path = path;
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (t.columns.empty()) {
      t.columns = split(line);
      continue;
    }
    auto cells = split(line);
    if (cells.size() != t.columns.size()) {
      throw InputError(path, n, 0, "",
                       "a row of " + std::to_string(cells.size()) + " cells under a header of " +
                           std::to_string(t.columns.size()));
    }
    t.rows.push_back(std::move(cells));
    t.lines.push_back(n);
  }
  if (t.columns.empty()) throw Error(path + ": no header row");
  return t;
}

}  // namespace wetsep::analysis
