#include "commands.hpp"

#include <omp.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/decomposition/parts_info.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/solver/solid_parts.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep::cli {

namespace {

std::string hms(double s) {
  if (!(s >= 0.0) || s > 1e7) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

}  // namespace

Logger make_logger(bool quiet) {
  return Logger([quiet](LogLevel level, const std::string& msg) {
    if (level == LogLevel::warning) {
      std::cerr << "warning: " << msg << "\n";
    } else if (level == LogLevel::info && !quiet) {
      std::cout << msg << "\n";
    }
  });
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int run_case(const RunArgs& args, const Common& common, const std::atomic<bool>* stop) {
  // (Under mpirun rank 0 speaks; an error is said by the rank that meets it.)
  Logger log = args.root ? make_logger(common.quiet) : Logger([](LogLevel, const std::string&) {});
  const bool quiet = common.quiet || !args.root;
  Scene scene = load_case(args.case_file, args.profile);  // input errors before any output
  if (args.end_time > 0.0) scene.run.end_time = args.end_time;
  Simulation sim(std::move(scene), log);
  RunOptions opt;
  opt.transport = args.transport;
  opt.threads = args.threads;
  opt.stop = stop;
  opt.output_directory = args.output;
  opt.restart_from = args.restart;
  opt.end_time_override = args.end_time;
  const bool tty = isatty(fileno(stdout));
  if (!quiet) {
    opt.progress_interval = tty ? 0.5 : 10.0;
    opt.progress = [tty](const Progress& p) {
      char line[160];
      std::snprintf(line, sizeof line,
                    "t = %.4f of %.4f s | step %lld | %.0f steps/s | ETA %s | %zu particles",
                    p.time, p.end_time, p.step, p.steps_per_second, hms(p.eta_seconds).c_str(),
                    p.particles);
      if (tty)
        std::cout << "\r" << line << "   " << std::flush;
      else
        std::cout << line << std::endl;  // (a batch job's log shows each line as it comes)
    };
  }
  const RunStatus status = sim.run(opt);
  if (tty && !quiet) std::cout << "\n";
  const RunTimings& t = sim.timings();
  if (!quiet) {
    std::printf("%s: %lld steps, %.2f s simulated, %.1f s wall, %.1f s CPU; output in %s\n",
                status == RunStatus::finished ? "finished" : "interrupted", sim.steps(), sim.time(),
                t.total, t.cpu, sim.output_directory().c_str());
  }
  return status == RunStatus::finished ? 0 : 130;
}

namespace {

constexpr int kSplitMeasureSteps = 20;  // steps over which validate --ranks measures the costs

void print_split(const SplitPlan& p) {
  long long all = 0;
  for (int r = 0; r < p.ranks; ++r) all += p.fluid[r] + p.wall[r] + p.solids[r];
  std::printf(
      "  split over %d ranks at the start: recursive bisection on cells of %.4g m by the "
      "count of fluid and solid particles; at the costs per particle and step measured over %d "
      "steps (fluid %.3g us, wall %.3g us, solid %.3g us):\n",
      p.ranks, p.first_cell, p.measured_steps, 1e6 * p.cost_fluid, 1e6 * p.cost_wall,
      1e6 * p.cost_solid);
  for (int r = 0; r < p.ranks; ++r) {
    const Box& b = p.first_boxes[r];
    std::printf(
        "    rank %d: [%.4g %.4g %.4g] .. [%.4g %.4g %.4g] m, %lld fluid, %lld wall, %lld "
        "solids, %.3g ms per step\n",
        r, b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z(), p.first_fluid[r],
        p.first_wall[r], p.first_solids[r], 1e3 * p.first_cost[r]);
  }
  std::printf("    slowest rank over the mean: %.3f\n", p.first_imbalance);
  std::printf(
      "  split weighted by the measured costs (the run makes its boxes anew in this way where the "
      "slowest rank's step time exceeds the mean by more than run.rebalance_above):\n");
  long long halo = 0;
  for (int r = 0; r < p.ranks; ++r) {
    const Box& b = p.boxes[r];
    std::printf(
        "    rank %d: [%.4g %.4g %.4g] .. [%.4g %.4g %.4g] m, %lld fluid, %lld wall, %lld "
        "solids, %.3g ms per step, %lld within %.3g m of a shared border\n",
        r, b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z(), p.fluid[r], p.wall[r],
        p.solids[r], 1e3 * p.cost[r], p.halo[r], p.cell);
    halo += p.halo[r];
  }
  std::printf("    slowest rank over the mean: %.3f; halo %.1f %% of the particles\n", p.imbalance,
              all ? 100.0 * static_cast<double>(halo) / static_cast<double>(all) : 0.0);
}

}  // namespace

int validate_case(const std::string& file, const std::string& profile, int ranks,
                  const Common& common) {
  (void)common;
  Logger log = make_logger(true);  // warnings only; the summary below says the rest
  Scene scene = load_case(file, profile);
  // Building the simulation checks what the reader cannot: meshes load, particles fit, the
  // time step is stable. Nothing is written.
  Simulation sim(std::move(scene), log);
  RunOptions opt;  // place the particles (a region too small is an error), write nothing
  opt.write_output = false;
  sim.initialize(opt);
  std::cout << file << ": ok\n  " << sim.time_step_reason() << "\n";
  for (const auto& c : sim.scene().classes)
    std::cout << "  class " << c.name << ": " << c.count << " particles, density " << c.density
              << " kg/m^3, material " << c.material << "\n";
  if (sim.has_fluid()) std::cout << "  fluid: " << sim.fluid_summary() << "\n";
  for (const auto& w : sim.walls()) {
    const Box b = w->world_bounds(0.0);
    std::cout << "  wall " << w->name() << ": " << w->reference_mesh().triangles.size()
              << " triangles, box [" << b.min.transpose() << "] .. [" << b.max.transpose()
              << "] m\n";
  }
  if (ranks > 0) print_split(sim.plan_split(ranks, kSplitMeasureSteps));
  return 0;
}

namespace {

void print_memory(const MemoryReport& m) {
  std::printf("# memory: ");
  if (m.solid_particles)
    std::printf("solids %.1f MB (%.0f bytes per particle), ", m.solids_bytes / 1e6,
                m.bytes_per_solid());
  if (m.fluid_particles)
    std::printf("fluid %.1f MB (%.0f bytes per fluid particle, its %zu wall particles included), ",
                m.fluid_bytes / 1e6, m.bytes_per_fluid(), m.wall_particles);
  if (m.coupling_bytes) std::printf("coupling %.1f MB, ", m.coupling_bytes / 1e6);
  std::printf("resident %.1f MB after set-up, %.1f MB at the end, process peak %.1f MB\n",
              m.resident_at_start / 1e6, m.resident_now / 1e6, m.peak_resident / 1e6);
}

// A cache line's round trip (us) between the cores of the team's first two threads: a flag
// passed back and forth, up to 100 000 times or for 0.2 s, timed in blocks (the fastest). The
// two-thread speed-up depends on it (see docs/performance.md). 0 where there are not two cores.
double core_round_trip_us() {
  if (omp_get_num_procs() < 2) return 0.0;
  constexpr int kTrips = 100000;
  alignas(64) std::atomic<int> flag{0};  // 2i + 1: trip i asked; 2i + 2: answered; -1: done
  auto await = [&](auto&& ready) {
    for (int spins = 0; !ready(flag.load(std::memory_order_acquire)); ++spins)
      if (spins > 4096) std::this_thread::yield();
  };
  double us = 0.0;
#pragma omp parallel num_threads(2)
  {
    if (omp_get_num_threads() == 2 && omp_get_thread_num() == 0) {
      const auto t0 = std::chrono::steady_clock::now();
      auto elapsed = [&]() {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      };
      // In blocks of 64 trips (about 20 us), the fastest block's mean: a block in which the
      // scheduler ran something else on one of the cores (a loaded machine) measures that, not
      // the cores, and short blocks fit between such interruptions (with blocks of 1024 trips,
      // four busy processes on two cores gave 1.9 ms).
      constexpr int kBlock = 64;
      int trips = 0;
      double block_start = 0.0, best = 1e300;
      for (; trips < kTrips && (trips % kBlock != 0 || elapsed() < 0.2); ++trips) {
        if (trips % kBlock == 0) {
          const double now = elapsed();
          if (trips > 0) best = std::min(best, (now - block_start) / kBlock);
          block_start = now;
        }
        flag.store(2 * trips + 1, std::memory_order_release);
        await([&](int f) { return f == 2 * trips + 2; });
      }
      if (trips % kBlock == 0 && trips > 0)
        best = std::min(best, (elapsed() - block_start) / kBlock);
      us = best < 1e300 ? 1e6 * best : (trips > 0 ? 1e6 * elapsed() / trips : 0.0);
      flag.store(-1, std::memory_order_release);
    } else if (omp_get_num_threads() == 2) {
      for (int i = 0;; ++i) {
        await([&](int f) { return f == 2 * i + 1 || f == -1; });
        if (flag.load(std::memory_order_acquire) == -1) break;
        flag.store(2 * i + 2, std::memory_order_release);
      }
    }
  }
  return us;
}

// The clock the host reports (MHz of the first CPU in /proc/cpuinfo; 0 where it says none).
double cpu_mhz() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("cpu MHz", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return std::atof(line.c_str() + colon + 1);
    }
  return 0.0;
}

// The fluid step pass by pass (bench --passes): per pass the time per particle and per pair of
// one evaluation, the cycles per pair at the host's clock, and its share of the step; the pair
// loop by term as the time each term adds.
void print_passes(const sph::FluidSystem::PassProfile& p, const sph::FluidTimings& run,
                  long long steps, int threads) {
  const double n = static_cast<double>(std::max(p.particles, 1LL));
  const double pairs = static_cast<double>(std::max(p.fluid_pairs + p.wall_pairs, 1LL));
  const double mhz = cpu_mhz();
  // The update: the integration's time per step over the run (it is not repeated here).
  const double update = steps > 0 ? run.integrate / static_cast<double>(steps) : 0.0;
  const double step = p.neighbours + p.eos + p.walls + p.pair_loop[5] + update;
  std::printf(
      "# fluid step by pass, %d thread(s), the state at the end, the fastest of %d rounds: %lld "
      "fluid and %lld active wall particles; per fluid particle %.1f fluid and %.1f wall "
      "partners within the support; clock %.0f MHz (/proc/cpuinfo)\n",
      threads, p.reps, p.particles, p.wall_particles, p.fluid_pairs / n, p.wall_pairs / n, mhz);
  std::printf("# %-34s %12s %10s %12s %8s\n", "pass", "ns/particle", "ns/pair", "cycles/pair",
              "share");
  const auto row = [&](const char* name, double seconds_per_eval) {
    const double per_pair = 1e9 * seconds_per_eval / pairs;
    std::printf("# %-34s %12.1f %10.2f %12.1f %7.1f%%\n", name, 1e9 * seconds_per_eval / n,
                per_pair, per_pair * mhz * 1e-3, 100.0 * seconds_per_eval / step);
  };
  row("neighbour build (cell grids)", p.neighbours);
  row("equation of state", p.eos);
  row("wall extrapolation", p.walls);
  const char* names[6] = {"pair loop: walk, r, kernel gradient",
                          "  + continuity",
                          "  + pressure",
                          "  + Morris viscosity",
                          "  + artificial viscosity",
                          "  + density diffusion (= the step's)"};
  for (int k = 0; k < 6; ++k)
    row(names[k], k == 0 ? p.pair_loop[0] : p.pair_loop[k] - p.pair_loop[k - 1]);
  row("pair loop, all terms", p.pair_loop[5]);
  row("update (integration, the run's mean)", update);
  row("the step", step);
  std::printf(
      "# the step: %.3e fluid particle-steps/s; the pair loop alone %.3e particle-steps/s, "
      "%.3e pairs/s\n",
      n / step, n / p.pair_loop[5], pairs / p.pair_loop[5]);
}

}  // namespace

int bench(const BenchArgs& args, const Common& common) {
  if (!args.suite.empty()) {
    if (args.transport && args.transport->size() > 1)
      throw InputError("bench", 0, 0, "--suite",
                       "the speed-against-error suites run on one rank (without mpirun)");
    return bench_suite(args, common);
  }
  const std::string file =
      args.case_file.empty() ? std::string(WETSEP_CASES_DIR) + "/dry_drop.toml" : args.case_file;
  decomp::Transport* const ranks = args.transport;
  const int n_ranks = ranks ? ranks->size() : 1;
  // (Across ranks, rank 0 prints: the particles, particle-steps and CPU time summed over the
  // ranks, the wall time its own, which the steps' reductions keep in step with the others'.)
  auto printf_root = [&](const char* fmt, auto... a) {
    if (args.root) std::printf(fmt, a...);
  };
  printf_root("wetsep %s bench: %s%s (no output written)%s\n", WETSEP_VERSION, file.c_str(),
              args.profile.empty() ? "" : (", profile " + args.profile).c_str(),
              n_ranks > 1 || ranks ? (", " + std::to_string(n_ranks) + " ranks").c_str() : "");
  printf_root("%-8s %-10s %-9s %-10s %-10s %-14s %-14s\n", "threads", "particles", "steps",
              "wall_s", "cpu_s", "psteps/cpu_s", "psteps/wall_s");
  double base_wall = 0.0;
  MemoryReport last_memory;
  for (int threads : args.threads) {
    double best_wall = 1e300, best_cpu = 1e300, psteps = 0.0;
    std::vector<SolidSystem::ShardSize> shards;  // (of the last run of steps by shards)
    std::size_t particles = 0;
    long long steps = 0;
    for (int rep = 0; rep < std::max(args.repeat, 1); ++rep) {
      Logger log = make_logger(true);
      Scene scene = load_case(file, args.profile);
      if (args.end_time > 0.0) scene.run.end_time = args.end_time;
      Simulation sim(std::move(scene), log);
      RunOptions opt;
      opt.threads = threads;
      opt.write_output = false;
      opt.end_time_override = args.end_time;
      opt.transport = ranks;
      sim.initialize(opt);
      const double c0 = cpu_seconds();
      const auto w0 = std::chrono::steady_clock::now();
      double ps = 0.0;
      auto count = [&]() -> std::size_t {
        if (const auto phases = sim.parts_by_phase(); !phases.empty()) {
          std::size_t n = 0;  // (a coupled run: the owned spheres and fluid particles)
          for (const auto& ph : phases) n += static_cast<std::size_t>(ph.first->owned());
          return n;
        }
        return (sim.has_solids() ? sim.solids().particles().size() : 0) +
               (sim.has_fluid() ? sim.fluid().particles().size() : 0);
      };
      while (sim.time() < sim.scene().run.end_time - 0.5 * sim.time_step()) {
        // As run() does: the steps between the driver's tasks in one go. Particles are
        // removed after the last of them only, so the others had as many as before.
        const double before = static_cast<double>(count());
        const long long k = sim.advance_up_to(Simulation::kMaxBatch);
        ps += static_cast<double>(k - 1) * before + static_cast<double>(count());
      }
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      double cpu = cpu_seconds() - c0;
      last_memory = sim.memory();
      if (ranks) {
        double sums[2] = {cpu, ps};
        ranks->sum(sums, 2);
        cpu = sums[0];
        ps = sums[1];
        for (const auto& [parts, phase] : sim.parts_by_phase()) {
          if (common.quiet) break;
          // Per rank and phase: owned and ghost particles, and the traffic per step.
          const decomp::Traffic& t = parts->traffic();
          char line[384];
          std::snprintf(line, sizeof line,
                        "# rank, %s: %d owned, %d ghosts (%.1f %%); per step %.2f messages, %.0f "
                        "bytes; %lld hand-overs, %lld particles to another rank; %.1f MiB "
                        "resident; wall s in hand-overs %.2f, ghost updates %.2f, reductions "
                        "%.2f",
                        phase, parts->owned(), parts->ghosts(),
                        100.0 * parts->ghosts() / std::max(parts->owned(), 1),
                        static_cast<double>(t.messages) / std::max(1LL, sim.steps()),
                        static_cast<double>(t.bytes) / std::max(1LL, sim.steps()), t.handovers,
                        t.migrated, last_memory.peak_resident / 1048576.0, t.handover_s, t.update_s,
                        t.reduce_s);
          const std::vector<std::string> lines = ranks->gather(line);
          if (rep == 0 && threads == args.threads.front())
            for (std::size_t k = 0; k < lines.size(); ++k)
              printf_root("%s (rank %zu)\n", lines[k].c_str(), k);
        }
      }
      if (cpu < best_cpu) {
        best_cpu = cpu;
        best_wall = wall;
        psteps = ps;
        particles = count();
        if (ranks) {
          long long total = static_cast<long long>(particles);
          ranks->sum(&total, 1);
          particles = static_cast<std::size_t>(total);
        }
        steps = sim.steps();
        shards = sim.has_solids() ? sim.solids().shard_sizes() : decltype(shards){};
      }
      if (!common.quiet && args.root && rep == 0 && threads == args.threads.front() &&
          sim.has_fluid()) {
        const sph::FluidTimings& t = sim.fluid().timings();
        std::printf(
            "# fluid: %zu particles, %zu wall particles; phases (wall s): neighbours "
            "%.2f, wall boundary %.2f (of which the equation of state %.2f), forces %.2f, "
            "integration %.2f\n",
            sim.fluid().particles().size(), sim.fluid().wall_particles().size(), t.neighbours,
            t.boundary, t.eos, t.forces, t.integrate);
      }
      if (args.passes > 0 && args.root && rep == 0 && threads == args.threads.front() &&
          sim.has_fluid())
        print_passes(sim.fluid().profile_passes(args.passes), sim.fluid().timings(), sim.steps(),
                     threads);
      if (!common.quiet && args.root && rep == 0 && threads == args.threads.front() &&
          sim.has_coupling())
        std::printf("# coupling (wall s): %.2f\n", sim.coupling().time());
      if (!common.quiet && args.root && rep == 0 && threads == args.threads.front() &&
          sim.has_solids()) {
        const DemTimings& t = sim.solids().timings();
        std::printf(
            "# phases (wall s): neighbour %.2f (%lld builds), pair contacts %.2f, "
            "wall contacts %.2f (%lld cache refreshes, %.2f s), integration %.2f\n",
            t.neighbor, t.neighbor_builds, t.pair_contacts, t.wall_contacts, t.wall_cache_refreshes,
            t.wall_cache_time, t.integrate);
      }
    }
    if (base_wall == 0.0) base_wall = best_wall;
    printf_root("%-8d %-10zu %-9lld %-10.2f %-10.2f %-14.3e %-14.3e speed-up %.2f\n", threads,
                particles, steps, best_wall, best_cpu, psteps / best_cpu, psteps / best_wall,
                base_wall / best_wall);
    // (Where the host may place the cores near or far apart, this says which it was.)
    if (threads > 1 && !common.quiet && args.root)
      if (const double rt = core_round_trip_us(); rt > 0.0)
        std::printf("# %d threads: a cache line's round trip between the first two cores %.2f us\n",
                    threads, rt);
    if (!shards.empty() && !common.quiet && args.root) {
      std::string owned, ghosts;
      for (const auto& sh : shards) {
        owned += (owned.empty() ? "" : " + ") + std::to_string(sh.owned);
        ghosts += (ghosts.empty() ? "" : " + ") + std::to_string(sh.ghosts);
      }
      std::printf("# %d threads: the DEM steps by %zu shards of %s particles, with %s ghosts\n",
                  threads, shards.size(), owned.c_str(), ghosts.c_str());
    }
    std::fflush(stdout);
  }
  if (args.root) print_memory(last_memory);
  return 0;
}

int docs(const std::string& out, bool check) {
  const std::string text = case_reference_markdown();
  if (out.empty()) {
    std::cout << text;
    return 0;
  }
  if (check) {
    std::ifstream f(out);
    std::stringstream ss;
    ss << f.rdbuf();
    if (ss.str() != text) {
      std::cerr << out << " is out of date; regenerate it with: wetsep docs -o " << out << "\n";
      return 1;
    }
    return 0;
  }
  std::ofstream f(out);
  f << text;
  if (!f) throw Error("cannot write " + out);
  return 0;
}

}  // namespace wetsep::cli
