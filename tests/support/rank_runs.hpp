// Runs of the wetsep command line on several ranks (mpirun, --oversubscribe) from a test, and
// the frames they write read back by particle id, to compare runs on different numbers of ranks.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "wetsep/io/vtk_series.hpp"

namespace wetsep::test {

namespace fs = std::filesystem;

// A fresh folder for this test program's runs (named with `what` and the process id).
inline const fs::path& rank_runs_dir(const std::string& what) {
  static const fs::path d = [&] {
    fs::path p = fs::temp_directory_path() / ("wetsep_" + what + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

// Runs `args` of the command line `cli` on `ranks` ranks with `mpiexec` (0: without it); the
// output goes to log.txt in `dir`. Returns the exit status.
inline int run_on_ranks(const std::string& mpiexec, const std::string& cli, const fs::path& dir,
                        int ranks, const std::string& args) {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  std::string cmd =
      ranks > 0 ? mpiexec + " -np " + std::to_string(ranks) + " --oversubscribe " : "";
  cmd += cli + " " + args + " > " + (dir / "log.txt").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A copy of the case file `src` in `dir` with `lines` added to its [run] table, `tail` at its
// end (e.g. another [[removal]] zone) and its meshes' relative paths made absolute (so that the
// copy reads the same meshes): e.g. a case of the repository with `rebalance_above = 1.0` for a
// test of the rebalancing. Returns the copy's path.
inline fs::path case_copy_with_run_keys(const fs::path& src, const fs::path& dir,
                                        const std::string& lines, const std::string& tail = "") {
  std::ifstream in(src);
  EXPECT_TRUE(in.good()) << "cannot read " << src;
  std::ostringstream out;
  std::string line;
  bool added = false;
  while (std::getline(in, line)) {
    const std::string key = "mesh = \"";
    if (line.rfind(key, 0) == 0 && line.size() > key.size() && line[key.size()] != '/') {
      const std::size_t end = line.find('"', key.size());
      const fs::path rel = line.substr(key.size(), end - key.size());
      line = key + fs::weakly_canonical(src.parent_path() / rel).string() + line.substr(end);
    }
    out << line << "\n";
    if (!added && line == "[run]") {
      out << lines << "\n";
      added = true;
    }
  }
  EXPECT_TRUE(added) << src << " has no [run] table";
  out << tail;
  const fs::path copy = dir / src.filename();
  std::ofstream(copy) << out.str();
  return copy;
}

// run.json's numbers of a key, in order (e.g. the ranks' parts).
inline std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  std::vector<double> v;
  const std::string k = "\"" + key + "\": ";
  for (std::size_t at = json.find(k); at != std::string::npos; at = json.find(k, at + 1))
    v.push_back(std::atof(json.c_str() + at + k.size()));
  return v;
}

// The newest checkpoint of a run's folder (checkpoints/step_*.ckpt; empty: none).
inline std::string latest_checkpoint(const fs::path& run) {
  std::string ckpt;
  if (fs::exists(run / "checkpoints"))
    for (const auto& e : fs::directory_iterator(run / "checkpoints"))
      if (e.path().extension() == ".ckpt") ckpt = std::max(ckpt, e.path().string());
  return ckpt;
}

// A frame of a part by particle id: its position and the named arrays, as the frame holds them.
using Frame = std::map<long long, std::vector<double>>;

// Frame `frame` of `part` (<part>/<part>_<frame>.vtp, or its pieces _pK.vtp).
inline Frame read_frame(const fs::path& run, const std::string& part, int frame,
                        const std::vector<std::string>& arrays) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%06d", frame);
  const fs::path stem = run / part / (part + "_" + digits);
  std::vector<fs::path> files;
  if (fs::exists(stem.string() + ".vtp")) files.push_back(stem.string() + ".vtp");
  for (int k = 0; fs::exists(stem.string() + "_p" + std::to_string(k) + ".vtp"); ++k)
    files.push_back(stem.string() + "_p" + std::to_string(k) + ".vtp");
  Frame f;
  if (files.empty()) ADD_FAILURE() << stem << ": no frame";
  for (const fs::path& file : files) {
    const io::ReadBack rb = io::read_vtp(file.string());
    const std::vector<double>* id = nullptr;
    std::vector<const io::PointArray*> want(arrays.size(), nullptr);
    for (const auto& a : rb.arrays) {
      if (a.name == "id") id = &a.values;
      for (std::size_t k = 0; k < arrays.size(); ++k)
        if (a.name == arrays[k]) want[k] = &a;
    }
    if (!id || std::count(want.begin(), want.end(), nullptr)) {
      ADD_FAILURE() << file << ": no id or not every array asked for";
      return f;
    }
    for (std::size_t i = 0; i < id->size(); ++i) {
      const long long key = static_cast<long long>((*id)[i]);
      if (f.count(key)) ADD_FAILURE() << file << ": particle " << key << " in two pieces";
      std::vector<double>& q = f[key];
      for (int c = 0; c < 3; ++c) q.push_back(rb.points[3 * i + c]);
      for (const io::PointArray* a : want) {
        const std::size_t m = static_cast<std::size_t>(a->components);
        for (std::size_t c = 0; c < m; ++c) q.push_back(a->values[m * i + c]);
      }
    }
  }
  return f;
}

// The last frame of `part` in a run's folder (-1: none).
inline int last_frame(const fs::path& run, const std::string& part) {
  int last = -1;
  for (const auto& e : fs::directory_iterator(run / part)) {
    const std::string n = e.path().filename().string();  // <part>_000123[_pK].vtp / .pvtp
    if (n.size() >= part.size() + 7)
      last = std::max(last, std::atoi(n.substr(part.size() + 1, 6).c_str()));
  }
  return last;
}

// The particles missing from either frame, those that differ at all, and the largest
// difference of a position.
struct Difference {
  std::size_t missing = 0, differ = 0;
  double max_dx = 0.0;
};

inline Difference compare(const Frame& a, const Frame& b) {
  Difference d;
  for (const auto& [id, q] : a) {
    const auto it = b.find(id);
    if (it == b.end()) {
      ++d.missing;
      continue;
    }
    if (q != it->second) ++d.differ;
    for (int c = 0; c < 3; ++c) d.max_dx = std::max(d.max_dx, std::abs(q[c] - it->second[c]));
  }
  d.missing += b.size() > a.size() - d.missing ? b.size() - (a.size() - d.missing) : 0;
  return d;
}

}  // namespace wetsep::test
