// The first interval checkpoint a run wrote (checkpoint files are named by step, so the
// smallest name is the earliest), and a run continued from it.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "wetsep/solver/simulation.hpp"

namespace wetsep::test {

inline std::string earliest_checkpoint(const std::filesystem::path& output_dir) {
  std::string first;
  for (const auto& e : std::filesystem::directory_iterator(output_dir / "checkpoints")) {
    const std::string name = e.path().filename().string();
    if (first.empty() || name < std::filesystem::path(first).filename().string())
      first = e.path().string();
  }
  return first;
}

// `scene` run to its end into dir_a (with `opt`; checkpoints at scene.checkpoint.interval), then
// run again from its earliest checkpoint into dir_b (a copy of dir_a first when `copy`: the
// restart continues that run's tables): the two finished simulations.
struct RestartedRuns {
  std::unique_ptr<Simulation> a, b;
};
inline RestartedRuns run_and_restart(const Scene& scene, Logger& log, RunOptions opt,
                                     const std::filesystem::path& dir_a,
                                     const std::filesystem::path& dir_b, bool copy = false) {
  RestartedRuns r;
  opt.output_directory = dir_a.string();
  r.a = std::make_unique<Simulation>(scene, log);
  EXPECT_EQ(r.a->run(opt), RunStatus::finished);
  if (copy)
    std::filesystem::copy(dir_a, dir_b,
                          std::filesystem::copy_options::recursive |
                              std::filesystem::copy_options::overwrite_existing);
  const std::string ckpt = earliest_checkpoint(copy ? dir_b : dir_a);
  EXPECT_FALSE(ckpt.empty());
  opt.output_directory = dir_b.string();
  opt.restart_from = ckpt;
  r.b = std::make_unique<Simulation>(scene, log);
  EXPECT_EQ(r.b->run(opt), RunStatus::finished);
  return r;
}

}  // namespace wetsep::test
