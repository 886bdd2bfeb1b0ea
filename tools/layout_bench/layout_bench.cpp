// wetsep_layout_bench: what it costs two threads to share arrays, each working on its half.
//
// The loop is the DEM step's drift (first half kick, then the positions) over 1000 spheres, with
// two spin barriers per step as the step has, for 50 000 steps. It runs on one thread over all
// spheres, then on two threads over their halves, with the arrays laid out four ways:
//   shared     one array per quantity, the halves next to each other (as the DEM has them);
//   private    each thread its own copy of every array;
//   gap        shared, with unused elements between the halves and around each array;
//   between    shared, with unused elements between the halves only;
//   around     shared, with unused elements around each array only;
//   downwards  shared, with unused elements around each array, thread 0 going downwards.
// It prints the microseconds per step of each thread's drift. Then, with private copies and ten
// drifts per step (a step's worth of work), what one or three barriers per step cost, with and
// without 110 cache lines written by each thread and read by the other (the ghost copies of a
// boundary of ~100 spheres in a domain decomposition). Where the two cores are far apart
// (a cache line's round trip of 0.3-0.5 us), the shared layout loses what the private one keeps:
// the hardware prefetchers run past the end of a thread's half into lines the other core has
// just written, and that core must take them back. See docs/performance.md.
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "wetsep/core/spin_barrier.hpp"

namespace {

using Vec3 = Eigen::Vector3d;

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The arrays of one layout: `around` unused elements before and after the n (+ gap) used ones.
struct Arrays {
  std::vector<Vec3> x, v, w, f, f_ext, torque, x0;
  std::vector<double> inv_m, inv_i;
  int around = 0;
  Arrays(int n, int around_) : around(around_) {
    const std::size_t size = n + 2 * around;
    x.assign(size, Vec3(0.01, 0.02, 0.03));
    v.assign(size, Vec3::Zero());
    w.assign(size, Vec3::Zero());
    f.assign(size, Vec3(0.0, 0.0, -1e-3));
    f_ext.assign(size, Vec3::Zero());
    torque.assign(size, Vec3(1e-9, 0.0, 0.0));
    x0 = x;
    inv_m.assign(size, 1.0);
    inv_i.assign(size, 1.0);
  }
};

// The drift of spheres [b, e) (downwards if asked); returns the largest squared displacement.
__attribute__((noinline)) double drift(Arrays& a, int b, int e, bool down, double h, double dt) {
  Vec3* const X = a.x.data() + a.around;
  Vec3* const V = a.v.data() + a.around;
  Vec3* const W = a.w.data() + a.around;
  const Vec3* const F = a.f.data() + a.around;
  const Vec3* const FE = a.f_ext.data() + a.around;
  const Vec3* const TQ = a.torque.data() + a.around;
  const Vec3* const X0 = a.x0.data() + a.around;
  const double* const IM = a.inv_m.data() + a.around;
  const double* const II = a.inv_i.data() + a.around;
  double m = 0.0;
  for (int c = b; c < e; ++c) {
    const int i = down ? e - 1 - (c - b) : c;
    const Vec3 vi = V[i] + (h * IM[i]) * (F[i] + FE[i]);
    V[i] = vi;
    W[i] += (h * II[i]) * TQ[i];
    const Vec3 xi = X[i] + dt * vi;
    X[i] = xi;
    m = std::max(m, (xi - X0[i]).squaredNorm());
  }
  return m;
}

constexpr int kSpheres = 1000, kSteps = 50000;

// Each thread's drift time per step (us) over kSteps, with `threads` threads.
std::vector<double> run(int threads, bool own_copies, int gap, int around, bool down) {
  Arrays shared(kSpheres + gap, around);
  std::vector<double> per_thread(threads, 0.0);
  wetsep::SpinBarrier barrier;
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num(), team = omp_get_num_threads();
    const int half = kSpheres / team;
    // The thread's spheres: [b, e) of the shared arrays (the second half after the gap), or all
    // of its own copy's first half.
    int b = tid * half + (tid > 0 ? gap : 0), e = tid + 1 == team ? kSpheres + gap : b + half;
    std::vector<Arrays> mine;
    if (own_copies) {
      mine.emplace_back(half, around);
      b = 0;
      e = half;
    }
    Arrays& a = own_copies ? mine[0] : shared;
    double busy = 0.0, sink = 0.0;
    for (int s = 0; s < kSteps; ++s) {
      const double t0 = now();
      sink += drift(a, b, e, down && tid == 0, 1e-6, 1e-6);
      busy += now() - t0;
      barrier.wait(team);
      barrier.wait(team);
    }
    per_thread[tid] = 1e6 * busy / kSteps + (sink < 0.0 ? 1.0 : 0.0);
  }
  return per_thread;
}

// Wall time per step (us) of `threads` threads, each with its own copy of its spheres and
// `reps` drifts per step, `barriers` barriers per step, and `lines` cache lines written by each
// thread and read by the others after the first barrier (double-buffered by the step's parity).
double run_exchange(int threads, int reps, int barriers, int lines) {
  struct alignas(64) Line {
    double v[8];
  };
  std::vector<Line> ghosts[2] = {std::vector<Line>(threads * (lines + 1)),
                                 std::vector<Line>(threads * (lines + 1))};
  wetsep::SpinBarrier barrier;
  double sink = 0.0;
  const double t0 = now();
#pragma omp parallel num_threads(threads) reduction(+ : sink)
  {
    const int tid = omp_get_thread_num(), team = omp_get_num_threads();
    Arrays mine(kSpheres / team, 0);
    for (int s = 0; s < kSteps; ++s) {
      std::vector<Line>& g = ghosts[s & 1];
      for (int l = 0; l < lines; ++l) g[tid * (lines + 1) + l].v[0] = s + l;  // this thread's
      barrier.wait(team);
      for (int t = 0; t < team; ++t)
        if (t != tid)
          for (int l = 0; l < lines; ++l) sink += g[t * (lines + 1) + l].v[0];  // the others'
      for (int r = 0; r < reps; ++r) sink += drift(mine, 0, kSpheres / team, false, 1e-6, 1e-6);
      for (int b = 1; b < barriers; ++b) barrier.wait(team);
    }
  }
  const double us = 1e6 * (now() - t0) / kSteps;
  return sink < 0.0 ? -us : us;
}

}  // namespace

int main() {
  struct Layout {
    const char* name;
    bool own_copies;
    int gap, around;
    bool down;
  };
  const Layout layouts[] = {{"shared", false, 0, 0, false},    {"private", true, 0, 0, false},
                            {"gap", false, 342, 2048, false},  {"between", false, 342, 0, false},
                            {"around", false, 0, 2048, false}, {"downwards", false, 0, 2048, true}};
  std::printf("drift of %d spheres, %d steps, two spin barriers per step (us per step)\n", kSpheres,
              kSteps);
  std::printf("%-10s %12s %20s\n", "layout", "one thread", "two threads (0 / 1)");
  for (const Layout& l : layouts) {
    const std::vector<double> one = run(1, false, 0, l.around, false);
    const std::vector<double> two = run(2, l.own_copies, l.gap, l.around, l.down);
    std::printf("%-10s %12.2f %12.2f / %.2f\n", l.name, one[0], two[0],
                two.size() > 1 ? two[1] : 0.0);
  }
  constexpr int kReps = 10;
  const double one = run_exchange(1, kReps, 1, 0);
  std::printf("\nprivate copies, %d drifts per step: one thread %.2f us per step\n", kReps, one);
  std::printf("%-9s %-6s %14s %16s\n", "barriers", "lines", "two threads", "cost per step");
  for (const int barriers : {1, 3})
    for (const int lines : {0, 110}) {
      const double two = run_exchange(2, kReps, barriers, lines);
      std::printf("%-9d %-6d %11.2f us %13.2f us\n", barriers, lines, two, two - 0.5 * one);
    }
  return 0;
}
