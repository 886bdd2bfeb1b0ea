// The reference tables of ../shared/reference (and tests/data): CSV files with '#' comment lines,
// a header row and cells as text (a cell in double quotes may hold commas). Used by the validation
// analyses, the bench and the tests.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace wetsep::analysis {

struct ReferenceTable {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // file line of each row (for messages)

  // Index of a column; wetsep::Error naming the file and the column if there is none.
  std::size_t column(const std::string& name) const;
  // A cell as a number; wetsep::InputError naming the file, line and column if it is not one.
  double number(std::size_t row, const std::string& name) const;
  const std::string& text(std::size_t row, const std::string& name) const {
    return rows[row][column(name)];
  }
  // The first row whose column `key` holds `value`; wetsep::Error if none does.
  std::size_t find(const std::string& key, const std::string& value) const;
};

// Reads the table; wetsep::Error naming the file if it cannot be opened, has no header, or a row
// has another number of cells than the header.
ReferenceTable read_reference_table(const std::string& path);

}  // namespace wetsep::analysis
