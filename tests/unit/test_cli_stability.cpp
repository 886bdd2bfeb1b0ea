// The stability monitor from the command line: a run that exceeds its speed limit stops at once
// with a message naming the quantity, the particle, its position and the time, exit status 3, a
// last frame in a series that still opens, a checkpoint beside the interval ones, and run.json
// saying "unstable".
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/command.hpp"
#include "wetsep/io/vtk_series.hpp"

namespace fs = std::filesystem;

TEST(CliStability, ARunawayStopsWithExitThreeALastFrameAndACheckpoint) {
  const fs::path dir =
      fs::temp_directory_path() / ("wetsep_cli_stability_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "out";
  // 20 spheres falling from 5-10 cm: they pass 0.5 m/s after about 0.05 s of free fall.
  std::ostringstream c;
  c << "[run]\nend_time = 0.2\nmax_speed = 0.5\n\n"
    << "[[materials]]\nname = \"m\"\n\n"
    << "[[solids.class]]\nname = \"grain\"\ndensity = 1000.0\ndiameter = 0.004\n"
    << "material = \"m\"\ncount = 20\n"
    << "insertion = { region = { min = [0.005, 0.005, 0.05], max = [0.095, 0.035, 0.1] } }\n\n"
    << "[[walls]]\nname = \"tank\"\nmesh = \"" << WETSEP_SOURCE_DIR << "/geometry/tank.stl\"\n"
    << "material = \"m\"\n\n"
    << "[output]\ndirectory = \"" << out.string() << "\"\ninterval = 0.01\n\n"
    << "[checkpoint]\ninterval = 0.02\n";
  std::ofstream(dir / "c.toml") << c.str();
  const auto r =
      wetsep::test::run_command("", WETSEP_CLI, "run --quiet " + (dir / "c.toml").string());
  std::printf("%s", r.out.c_str());
  EXPECT_EQ(r.code, 3) << r.out;
  for (const char* part : {"unstable at t = ", "the speed of solid particle ", "(class 'grain')",
                           " m/s at (", "above the limit 0.5 m/s"})
    EXPECT_NE(r.out.find(part), std::string::npos) << "no '" << part << "' in: " << r.out;
  // Free fall reaches 0.5 m/s after 0.051 s: the frames at 0, 0.01, ..., 0.05 and the last one.
  const auto entries = wetsep::io::read_pvd((out / "c.pvd").string());
  double last = 0.0;
  int frames = 0;
  for (const auto& e : entries) {
    last = std::max(last, e.time);
    frames += e.part == "solids";
    EXPECT_TRUE(fs::exists(out / e.file)) << e.file;
  }
  EXPECT_EQ(frames, 7);
  EXPECT_GT(last, 0.05);
  EXPECT_LT(last, 0.06);
  bool unstable_ckpt = false, interval_ckpt = false;
  for (const auto& e : fs::directory_iterator(out / "checkpoints")) {
    const std::string name = e.path().filename().string();
    unstable_ckpt = unstable_ckpt || name.rfind("unstable_step_", 0) == 0;
    interval_ckpt = interval_ckpt || name.rfind("step_", 0) == 0;
  }
  EXPECT_TRUE(unstable_ckpt) << "no checkpoint of the unstable state";
  // That checkpoint is for a look, not for a restart: refused as bad input, naming the file.
  for (const auto& e : fs::directory_iterator(out / "checkpoints")) {
    if (e.path().filename().string().rfind("unstable_step_", 0) != 0) continue;
    const auto rr = wetsep::test::run_command(
        "", WETSEP_CLI,
        "run --quiet " + (dir / "c.toml").string() + " --restart " + e.path().string());
    EXPECT_EQ(rr.code, 2) << rr.out;
    EXPECT_NE(rr.out.find(e.path().filename().string()), std::string::npos) << rr.out;
    EXPECT_NE(rr.out.find("went unstable"), std::string::npos) << rr.out;
  }
  EXPECT_TRUE(interval_ckpt) << "the interval checkpoints must be kept";
  std::ifstream j(out / "run.json");
  std::stringstream js;
  js << j.rdbuf();
  EXPECT_NE(js.str().find("\"status\": \"unstable\""), std::string::npos) << js.str();
  EXPECT_NE(js.str().find("\"error\": \"unstable at t = "), std::string::npos);
  fs::remove_all(dir);
}
