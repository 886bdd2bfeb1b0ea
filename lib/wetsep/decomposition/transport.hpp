// What the parts of a decomposed run say to one another, without saying how: the run across
// processes implements it with MPI (parallel/ranks.hpp), and the physics and the decomposition
// see only this. Every call is collective: every part makes it, in the same order.
#pragma once

#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"

namespace wetsep::decomp {

// A message: values appended as bytes and read back in the same order (plain values: numbers,
// Eigen's fixed-size vectors, structs of them; copied as their bytes).
class Bytes {
 public:
  template <class T>
  void put(const T& v) {
    const std::size_t o = data.size();
    data.resize(o + sizeof(T));
    std::memcpy(data.data() + o, &v, sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    const std::size_t o = data.size();
    data.resize(o + v.size() * sizeof(T));
    if (!v.empty()) std::memcpy(data.data() + o, v.data(), v.size() * sizeof(T));
  }
  std::vector<char> data;
};

// Reads a message from its start.
class BytesReader {
 public:
  BytesReader(const char* p, std::size_t n) : p_(p), end_(p + n) {}
  explicit BytesReader(const std::vector<char>& v) : BytesReader(v.data(), v.size()) {}
  template <class T>
  T get() {
    T v;
    need(sizeof(T));
    std::memcpy(static_cast<void*>(&v), p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    need(n * sizeof(T));
    std::vector<T> v(n);
    if (n) std::memcpy(static_cast<void*>(v.data()), p_, n * sizeof(T));
    p_ += n * sizeof(T);
    return v;
  }
  bool done() const { return p_ == end_; }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n)
      throw Error("decomposition: a message ended early");
  }
  const char* p_;
  const char* end_;
};

class Transport {
 public:
  virtual ~Transport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Part u receives out[u] of every part v as in[v] (out and in sized size(); a part's own
  // entry is handed over too). Only the parts with a message for each other need to have one:
  // empty ones cost nothing but the count.
  virtual void exchange(const std::vector<std::vector<char>>& out,
                        std::vector<std::vector<char>>& in) = 0;
  // The same where every part knows what it receives: in[v] sized by the caller to the bytes
  // part v sends it (empty: nothing), and only the parts with a message send one (no counts).
  virtual void exchange_sized(const std::vector<std::vector<char>>& out,
                              std::vector<std::vector<char>>& in) = 0;
  // Element-wise over the parts, the result at every part.
  virtual void max(double* v, int n) = 0;
  virtual void min(double* v, int n) = 0;
  virtual void sum(double* v, int n) = 0;
  virtual void sum(long long* v, int n) = 0;
  // Every part's string, in part order, at every part.
  virtual std::vector<std::string> gather(const std::string& s) = 0;
};

}  // namespace wetsep::decomp
