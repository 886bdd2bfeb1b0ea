#include "wetsep/parallel/ranks.hpp"

#include <mpi.h>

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
