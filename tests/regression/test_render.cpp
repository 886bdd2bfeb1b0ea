// Pictures without a display: `wetsep render`, `wetsep plot` and `wetsep image-stats` on a short
// dry drop, under the private Xvfb the command line starts. The pictures must exist, have the
// size asked for and not be blank; bad input exits with 2 and names the file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "support/command.hpp"
#include "support/files.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/render/render.hpp"

namespace fs = std::filesystem;
using wetsep::render::image_statistics;
using wetsep::render::ImageStatistics;

namespace {

using Result = wetsep::test::CommandResult;

// Runs the command line without a display, so that it has to start its own X server.
Result run(const std::string& args) {
  return wetsep::test::run_command("env -u DISPLAY", WETSEP_CLI, args);
}

using wetsep::test::temp_dir;

void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
}

void expect_picture(const fs::path& png, int width, int height) {
  ASSERT_TRUE(fs::is_regular_file(png)) << png;
  const ImageStatistics s = image_statistics(png.string());
  EXPECT_EQ(s.width, width) << png;
  EXPECT_EQ(s.height, height) << png;
  EXPECT_FALSE(s.blank()) << png << ": std " << s.std_luminance << ", " << s.colours << " colours";
  EXPECT_GT(s.std_luminance, 5.0) << png;
  EXPECT_GT(s.colours, 50) << png;
}

}  // namespace

// One short dry drop (about 8 s), then every picture of a run and the errors that need one.
TEST(Render, SnapshotsAndClassHeightsOfADryDrop) {
  const fs::path dir = temp_dir("render_run");
  const fs::path out = dir / "out";
  Result r = run("run " + std::string(WETSEP_SOURCE_DIR) +
                 "/cases/dry_drop.toml --end-time 0.05 -o " + out.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;

  const fs::path pics = dir / "pictures";
  r = run("render " + out.string() + " --time 0 0.05 --view front iso --size 640x360 -o " +
          pics.string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* name : {"snapshot_front_t0.png", "snapshot_iso_t0.png",
                           "snapshot_front_t0.05.png", "snapshot_iso_t0.05.png"}) {
    expect_picture(pics / name, 640, 360);
    EXPECT_NE(r.out.find((pics / name).string()), std::string::npos) << r.out;
  }
  // The particles fall: the pictures of the two times differ.
  const ImageStatistics a = image_statistics((pics / "snapshot_front_t0.png").string());
  const ImageStatistics b = image_statistics((pics / "snapshot_front_t0.05.png").string());
  EXPECT_NE(a.mean_luminance, b.mean_luminance);

  // Defaults: the first and the last frame, front view, in OUTDIR/pictures.
  r = run("render " + out.string() + " --size 320x240");
  ASSERT_EQ(r.code, 0) << r.out;
  expect_picture(out / "pictures" / "snapshot_front_t0.png", 320, 240);
  expect_picture(out / "pictures" / "snapshot_front_t0.05.png", 320, 240);

  r = run("image-stats " + (out / "pictures" / "snapshot_front_t0.png").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.rfind("width=320 height=240 mean=", 0), 0u) << r.out;
  EXPECT_NE(r.out.find(" colours="), std::string::npos) << r.out;

  // Two runs in one chart: light and heavy of each.
  const fs::path heights = dir / "heights.png";
  r = run("plot heights " + out.string() + " " + out.string() +
          " --label S1 S2 --size 800x500 -o " + heights.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("4 curves"), std::string::npos) << r.out;
  expect_picture(heights, 800, 500);

  r = run("render " + out.string() + " --time 7");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("outside the series"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find((out / "dry_drop.pvd").string()), std::string::npos) << r.out;

  r = run("render " + out.string() + " --size 12");
  EXPECT_EQ(r.code, 2) << r.out;
  fs::remove_all(dir);
}

// A run across 2 ranks: each frame of the solids a .pvtp naming a piece per rank; the picture
// holds the particles of both pieces.
TEST(Render, ARunAcrossTwoRanks) {
  const fs::path dir = temp_dir("render_ranks");
  const fs::path out = dir / "out";
  Result r = wetsep::test::run_command(
      "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " +
          std::string(WETSEP_MPIEXEC) + " -np 2 --oversubscribe",
      WETSEP_CLI,
      "run " + std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml -t 1 --end-time 0.05 -o " +
          out.string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_TRUE(fs::exists(out / "solids" / "solids_000005.pvtp"));
  const fs::path pics = dir / "pictures";
  r = run("render " + out.string() + " --time 0.05 --size 640x360 -o " + pics.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("1000 solids"), std::string::npos) << r.out;
  expect_picture(pics / "snapshot_front_t0.05.png", 640, 360);
  fs::remove_all(dir);
}

TEST(Render, PartitionCurve) {
  const fs::path dir = temp_dir("render_partition");
  const fs::path csv = dir / "partition.csv";
  write(csv, "density,sink_fraction\n900,0\n1000,0.1\n1050,0.5\n1100,0.9\n1200,1\n");
  const fs::path png = dir / "partition.png";
  const Result r = run("plot partition " + csv.string() + " --rho50 1050 --ep 35 -o " +
                       png.string() + " --size 600x400");
  ASSERT_EQ(r.code, 0) << r.out;
  expect_picture(png, 600, 400);
  // The cut density's history from the stats.csv beside it (nan while the curve has no cut).
  const fs::path history = dir / "cut.png";
  const std::string flags =
      " -o " + png.string() + " --history " + history.string() + " --size 600x400";
  const Result none = run("plot partition " + csv.string() + flags);
  EXPECT_EQ(none.code, 2) << none.out;  // no stats.csv beside it
  EXPECT_NE(none.out.find("stats.csv"), std::string::npos) << none.out;
  write(dir / "stats.csv",
        "time,separated,cut_density,ecart_probable\n0,0,nan,nan\n0.5,0,1120,nan\n1,0,1080,"
        "40\n1.5,1,1050,25\n2,1,1041,15\n");
  const Result h = run("plot partition " + csv.string() + flags);
  ASSERT_EQ(h.code, 0) << h.out;
  EXPECT_NE(h.out.find("(4 rows)"), std::string::npos) << h.out;
  expect_picture(history, 600, 400);
  write(dir / "stats.csv", "time,separated\n0,0\n");
  const Result old = run("plot partition " + csv.string() + flags);
  EXPECT_EQ(old.code, 2) << old.out;
  EXPECT_NE(old.out.find("cut_density"), std::string::npos) << old.out;
  fs::remove_all(dir);
}

TEST(Render, ImageStatsFlagsABlankPicture) {
  const fs::path dir = temp_dir("render_blank");
  // A 16 x 16 white PNG.
  static const unsigned char white[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49,
      0x48, 0x44, 0x52, 0x00, 0x00, 0x00, 0x10, 0x00, 0x00, 0x00, 0x10, 0x08, 0x02,
      0x00, 0x00, 0x00, 0x90, 0x91, 0x68, 0x36, 0x00, 0x00, 0x00, 0x14, 0x49, 0x44,
      0x41, 0x54, 0x78, 0xda, 0x63, 0xf8, 0x4f, 0x22, 0x60, 0x18, 0xd5, 0x30, 0xaa,
      0x61, 0xf8, 0x6a, 0x00, 0x00, 0xaf, 0xad, 0xfd, 0x1f, 0x6d, 0xe8, 0xa0, 0xca,
      0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  const fs::path blank = dir / "white.png";
  {
    std::ofstream f(blank, std::ios::binary);
    f.write(reinterpret_cast<const char*>(white), sizeof white);
  }
  const ImageStatistics s = image_statistics(blank.string());
  EXPECT_EQ(s.width, 16);
  EXPECT_EQ(s.colours, 1);
  EXPECT_TRUE(s.blank());
  const Result r = run("image-stats " + blank.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("width=16 height=16"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("blank=1"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(Render, BadInputExitsWithTwoAndNamesTheFile) {
  const fs::path dir = temp_dir("render_bad");
  const fs::path missing = dir / "no_such_run";
  Result r = run("render " + missing.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(missing.string()), std::string::npos) << r.out;

  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  r = run("render " + empty.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(".pvd"), std::string::npos) << r.out;

  r = run("plot heights " + empty.string() + " -o " + (dir / "h.png").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find((empty / "stats.csv").string()), std::string::npos) << r.out;

  const fs::path bad_csv = dir / "bad.csv";
  write(bad_csv, "density,sink_fraction\n1000,abc\n");
  r = run("plot partition " + bad_csv.string() + " -o " + (dir / "p.png").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(bad_csv.string() + ":2"), std::string::npos) << r.out;

  r = run("image-stats " + (dir / "none.png").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("none.png"), std::string::npos) << r.out;
  EXPECT_THROW(image_statistics(bad_csv.string()), wetsep::InputError);
  fs::remove_all(dir);
}

TEST(RenderDisplay, NoXServerAndNoXvfbIsAClearError) {
  // PATH without Xvfb and no DISPLAY: the message says what to install; exit code 1.
  const fs::path dir = temp_dir("render_nox");
  write(dir / "p.csv", "density,sink_fraction\n1000,0.5\n");
  const std::string cmd = "env -u DISPLAY PATH=" + dir.string() + " " + std::string(WETSEP_CLI) +
                          " plot partition " + (dir / "p.csv").string() + " -o " +
                          (dir / "p.png").string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 1) << out;
  EXPECT_NE(out.find("apt-get install xvfb"), std::string::npos) << out;
  fs::remove_all(dir);
}
