// The ranks of a run: the processes mpirun started (MPI_COMM_WORLD), or one rank without it. The
// physics does not know about ranks; the command line holds the Ranks of the process and passes
// what the parts of a run need (the reductions, the rank and the count).
//
// MPI is initialised only where the process was started by mpirun (or another launcher that
// sets Open MPI's or PMIx's rank variables): a run without it is one rank and starts no MPI at
// all, as before. The threads of a rank are OpenMP's; MPI is called from one thread
// (MPI_THREAD_FUNNELED).
#pragma once

#include <string>
#include <vector>

#include "wetsep/decomposition/transport.hpp"

namespace wetsep::parallel {

class Ranks final : public decomp::Transport {
 public:
  // Initialises MPI where launched by mpirun (once per process; throws Error if it fails).
  Ranks(int& argc, char**& argv);
  ~Ranks();  // finalises MPI where it was initialised
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  bool root() const { return rank_ == 0; }
  bool mpi() const { return mpi_; }  // MPI initialised (and finalised) by this object
  // Whether the environment says a launcher started this process as one of several ranks.
  static bool launched();

  // Collective (every rank calls them in the same order): the sum, the largest value, and the
  // element-wise sums over all ranks.
  double sum(double v) const;
  long long sum(long long v) const;
  double max(double v) const;
  std::vector<double> sum(const std::vector<double>& v) const;
  // Every rank's string, in rank order, at every rank.
  std::vector<std::string> gather(const std::string& s) const;
  // The decomposition's transport (decomposition/transport.hpp): messages between the ranks
  // (their sizes by MPI_Alltoall, the bytes point to point where there are any) and reductions.
  void exchange(const std::vector<std::vector<char>>& out,
                std::vector<std::vector<char>>& in) override;
  void exchange_sized(const std::vector<std::vector<char>>& out,
                      std::vector<std::vector<char>>& in) override;
  void max(double* v, int n) override;
  void min(double* v, int n) override;
  void sum(double* v, int n) override;
  void sum(long long* v, int n) override;
  std::vector<std::string> gather(const std::string& s) override {
    return static_cast<const Ranks*>(this)->gather(s);
  }
  void barrier() const;
  // Stops every rank now with this exit status (after a rank's error that the others cannot
  // know of: none of them waits for a message that will never come).
  [[noreturn]] void abort(int status) const;

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

}  // namespace wetsep::parallel
