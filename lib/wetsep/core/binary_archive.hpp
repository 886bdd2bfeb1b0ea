// A small binary archive for checkpoints: little-endian raw values, length-prefixed vectors and
// strings. Plain C++ (no VTK).
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "wetsep/core/error.hpp"

namespace wetsep::io {

class BinaryWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_standard_layout_v<T>);  // plain values, Eigen fixed vectors, PODs
    const auto* p = reinterpret_cast<const char*>(&v);
    buf_.insert(buf_.end(), p, p + sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    static_assert(std::is_standard_layout_v<T>);  // plain values, Eigen fixed vectors, PODs
    put<std::uint64_t>(v.size());
    const auto* p = reinterpret_cast<const char*>(v.data());
    buf_.insert(buf_.end(), p, p + sizeof(T) * v.size());
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    buf_.insert(buf_.end(), s.begin(), s.end());
  }
  const std::vector<char>& bytes() const { return buf_; }

 private:
  std::vector<char> buf_;
};

class BinaryReader {
 public:
  BinaryReader(std::vector<char> bytes, std::string name)
      : buf_(std::move(bytes)), name_(std::move(name)) {}
  template <class T>
  T get() {
    static_assert(std::is_standard_layout_v<T>);  // plain values, Eigen fixed vectors, PODs
    need(sizeof(T));
    T v;
    std::memcpy(static_cast<void*>(&v), buf_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (buf_.size() - pos_) / std::max<std::size_t>(sizeof(T), 1)) fail();
    std::vector<T> v(n);
    need(sizeof(T) * n);
    std::memcpy(static_cast<void*>(v.data()), buf_.data() + pos_, sizeof(T) * n);
    pos_ += sizeof(T) * n;
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(buf_.data() + pos_, n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == buf_.size(); }
  const std::string& name() const { return name_; }  // the file, for messages

 private:
  void need(std::size_t n) {
    if (pos_ + n > buf_.size()) fail();
  }
  [[noreturn]] void fail() const { throw Error(name_ + ": checkpoint is truncated or corrupt"); }
  std::vector<char> buf_;
  std::string name_;
  std::size_t pos_ = 0;
};

// Write bytes to `path` atomically (temporary file in the same folder, then rename).
void write_file_atomically(const std::string& path, const std::vector<char>& bytes);
void write_file_atomically(const std::string& path, const std::string& text);
std::vector<char> read_file(const std::string& path);  // throws Error naming the file

}  // namespace wetsep::io
