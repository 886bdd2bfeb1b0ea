#pragma once

#include <atomic>
#include <string>
#include <vector>

namespace wetsep::cli {

struct Common {
  bool quiet = false;
};
struct RunArgs {
  std::string case_file, restart, output, profile;
  int threads = 0;
  double end_time = -1.0;
};
struct BenchArgs {
  std::string case_file;
  std::vector<int> threads{1, 2};
  double end_time = -1.0;
  int repeat = 1;
  bool dam_break = false;                    // the Martin & Moyce dam break at several resolutions
  std::vector<int> resolutions{10, 20, 30};  // particles across the column width a
  std::string reference;                     // martin_moyce_1952.csv (default: the shipped copies)
  bool settling = false;                     // the coupled single-sphere settling
  std::vector<double> spacings{0.004, 0.003, 0.0024};  // settling: fluid spacings (m)
  double density = 1200.0;                             // settling: sphere density
};

int run_case(const RunArgs& args, const Common& common, const std::atomic<bool>* stop);
int validate_case(const std::string& file, const std::string& profile, const Common& common);
int bench(const BenchArgs& args, const Common& common);
int docs(const std::string& out, bool check);

}  // namespace wetsep::cli
