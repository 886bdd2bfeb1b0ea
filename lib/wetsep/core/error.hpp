// Errors carry their context; the library throws, only the command line picks exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace wetsep {

// Any failure of the library. The message is complete and meant for the user.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad input: a case file, a mesh or a checkpoint the user gave us. Carries the location.
class InputError : public Error {
 public:
  InputError(std::string file, int line, int column, std::string key, const std::string& what)
      : Error(format(file, line, column, key, what)),
        file_(std::move(file)),
        line_(line),
        column_(column),
        key_(std::move(key)) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& key() const { return key_; }

 private:
  static std::string format(const std::string& file, int line, int column, const std::string& key,
                            const std::string& what) {
    // Built with append() rather than operator+ chains (gcc 12 warns falsely on those).
    std::string s;
    s.reserve(file.size() + key.size() + what.size() + 32);
    s.append(file);
    if (line > 0) s.append(":").append(std::to_string(line));
    if (column > 0) s.append(":").append(std::to_string(column));
    s.append(": ");
    if (!key.empty()) s.append("'").append(key).append("': ");
    s.append(what);
    return s;
  }

  std::string file_;
  int line_ = 0;
  int column_ = 0;
  std::string key_;
};

// A run that went unstable: a non-finite value or an unbounded velocity, found by the stability
// monitor after a step. The message names the quantity, the particle, its position and the time.
class InstabilityError : public Error {
 public:
  using Error::Error;
};

}  // namespace wetsep
