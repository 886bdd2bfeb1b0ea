#include "wetsep/parallel/ranks.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdlib>

#include "wetsep/core/error.hpp"

namespace wetsep::parallel {

bool Ranks::launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

Ranks::Ranks(int& argc, char**& argv) {
  if (!launched()) return;
  int ready = 0;
  MPI_Initialized(&ready);
  if (!ready) {
    int provided = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw Error("MPI: initialisation failed");
    if (provided < MPI_THREAD_FUNNELED)
      throw Error(
          "MPI: the library does not support calls from the main thread of a threaded "
          "process (MPI_THREAD_FUNNELED)");
    mpi_ = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Ranks::~Ranks() {
  if (mpi_) MPI_Finalize();
}

double Ranks::sum(double v) const {
  double out = v;
  if (size_ > 1) MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  return out;
}

long long Ranks::sum(long long v) const {
  long long out = v;
  if (size_ > 1) MPI_Allreduce(&v, &out, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  return out;
}

double Ranks::max(double v) const {
  double out = v;
  if (size_ > 1) MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

std::vector<double> Ranks::sum(const std::vector<double>& v) const {
  std::vector<double> out = v;
  if (size_ > 1 && !v.empty())
    MPI_Allreduce(v.data(), out.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_SUM,
                  MPI_COMM_WORLD);
  return out;
}

std::vector<std::string> Ranks::gather(const std::string& s) const {
  if (size_ == 1) return {s};
  const int n = static_cast<int>(s.size());
  std::vector<int> sizes(size_), offsets(size_);
  MPI_Allgather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int r = 0; r < size_; ++r) offsets[r] = total, total += sizes[r];
  std::string all(total, '\0');
  MPI_Allgatherv(s.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR,
                 MPI_COMM_WORLD);
  std::vector<std::string> out(size_);
  for (int r = 0; r < size_; ++r) out[r] = all.substr(offsets[r], sizes[r]);
  return out;
}

void Ranks::exchange(const std::vector<std::vector<char>>& out,
                     std::vector<std::vector<char>>& in) {
  in.assign(size_, {});
  in[rank_] = out[rank_];
  if (size_ == 1) return;
  std::vector<long long> n_out(size_), n_in(size_);
  for (int u = 0; u < size_; ++u) n_out[u] = u == rank_ ? 0 : static_cast<long long>(out[u].size());
  MPI_Alltoall(n_out.data(), 1, MPI_LONG_LONG, n_in.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD);
  for (int u = 0; u < size_; ++u)
    if (u != rank_) in[u].resize(n_in[u]);
  exchange_sized(out, in);
}

void Ranks::exchange_sized(const std::vector<std::vector<char>>& out,
                           std::vector<std::vector<char>>& in) {
  if (size_ == 1) {
    in[rank_] = out[rank_];
    return;
  }
  in[rank_] = out[rank_];
  // (A message of more than 2^31 bytes goes in pieces of 1 GiB.)
  constexpr long long kPiece = 1LL << 30;
  std::vector<long long> n_in(size_), n_out(size_);
  for (int u = 0; u < size_; ++u) {
    n_in[u] = u == rank_ ? 0 : static_cast<long long>(in[u].size());
    n_out[u] = u == rank_ ? 0 : static_cast<long long>(out[u].size());
  }
  std::vector<MPI_Request> req;
  for (int u = 0; u < size_; ++u) {
    if (u == rank_) continue;
    for (long long o = 0; o < n_in[u]; o += kPiece) {
      req.emplace_back();
      MPI_Irecv(in[u].data() + o, static_cast<int>(std::min(kPiece, n_in[u] - o)), MPI_CHAR, u, 7,
                MPI_COMM_WORLD, &req.back());
    }
  }
  for (int u = 0; u < size_; ++u) {
    if (u == rank_) continue;
    for (long long o = 0; o < n_out[u]; o += kPiece) {
      req.emplace_back();
      MPI_Isend(out[u].data() + o, static_cast<int>(std::min(kPiece, n_out[u] - o)), MPI_CHAR, u, 7,
                MPI_COMM_WORLD, &req.back());
    }
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
}

void Ranks::max(double* v, int n) {
  if (size_ > 1 && n > 0) MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
}

void Ranks::min(double* v, int n) {
  if (size_ > 1 && n > 0) MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
}

void Ranks::sum(double* v, int n) {
  if (size_ > 1 && n > 0) MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}

void Ranks::sum(long long* v, int n) {
  if (size_ > 1 && n > 0) MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
}

void Ranks::barrier() const {
  if (size_ > 1) MPI_Barrier(MPI_COMM_WORLD);
}

void Ranks::abort(int status) const {
  // (MPI may have been initialised before this object: abort through it whenever it runs.)
  int running = 0, done = 0;
  MPI_Initialized(&running);
  MPI_Finalized(&done);
  if (running && !done) MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}

}  // namespace wetsep::parallel
