// Bad fluid input is an InputError naming the file, line and key, raised before anything runs:
// a fill region outside every wall, a spacing too coarse for the region, a forced time step above
// the stable limit, a periodic extent too small for the kernel, an unknown fill wall.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "support/fluid_cases.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

// The error of building the simulation of the modified hydrostatic case.
InputError build_error(const std::vector<std::pair<std::string, std::string>>& set) {
  try {
    Scene s = test::load_validation_case("hydrostatic", set);
    Logger log;
    Simulation sim(s, log);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("", 0, 0, "", "");
}

}  // namespace

TEST(FluidInput, ShippedCaseBuildsWithWaterAndWallParticles) {
  Logger log;
  const Scene scene = test::load_validation_case("hydrostatic");
  const double dx = scene.fluid->spacing;
  Simulation sim(scene, log);
  EXPECT_TRUE(sim.has_fluid());
  EXPECT_FALSE(sim.has_solids());
  // 0.1 x 0.04 x 0.1 m of water: the lattice points dx/2 + k dx inside (20 x 8 x 20 at 5 mm).
  const auto across = [dx](double length) {
    return static_cast<std::size_t>(std::floor(length / dx + 1e-9));
  };
  const std::size_t expected = across(0.1) * across(0.04) * across(0.1);
  EXPECT_EQ(sim.fluid().particles().size(), expected) << "dx = " << dx;
  EXPECT_GT(sim.fluid().wall_particles().size(), expected);
  // Hydrostatic start: the bottom layer is denser than the top one.
  const auto& f = sim.fluid().particles();
  double rmin = 1e9, rmax = 0;
  for (double r : f.rho) rmin = std::min(rmin, r), rmax = std::max(rmax, r);
  EXPECT_GT(rmax, rmin * 1.003);
}

TEST(FluidInput, SpacingTooCoarseForTheRegion) {
  const InputError e = build_error({{"spacing", "0.015"}});
  EXPECT_EQ(e.key(), "fluid.fill[0]");
  EXPECT_GT(e.line(), 0);
  EXPECT_NE(std::string(e.what()).find("too coarse"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("hydrostatic.toml"), std::string::npos) << e.what();
}

TEST(FluidInput, TimeStepAboveTheStableLimit) {
  const InputError e = build_error({{"spacing", "0.005\ntime_step = 0.01"}});
  EXPECT_EQ(e.key(), "fluid.time_step");
  EXPECT_NE(std::string(e.what()).find("above the stable limit"), std::string::npos) << e.what();
}

TEST(FluidInput, FillRegionOutsideEveryWall) {
  const InputError e = build_error(
      {{"wall",
        "\"tank\"\n[[fluid.fill]]\nbox = { min = [0.3, 0.0, 0.0], max = [0.4, 0.04, 0.1] }"}});
  EXPECT_EQ(e.key(), "fluid.fill[1]");
  EXPECT_NE(std::string(e.what()).find("no fluid inside the walls"), std::string::npos) << e.what();
}

TEST(FluidInput, UnknownFillWallSuggestsTheDefinedOnes) {
  try {
    test::load_validation_case("hydrostatic", {{"wall", "\"tnak\""}});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "fluid.fill[0].wall");
    EXPECT_NE(std::string(e.what()).find("tank"), std::string::npos) << e.what();
  }
}

TEST(FluidInput, PeriodicExtentTooSmallForTheKernel) {
  try {
    Scene s = test::load_validation_case(
        "dam_break", {{"domain", "{ min = [-0.03, 0.0, -0.03], max = [0.3729, 0.012, 0.26] }"}});
    Logger log;
    Simulation sim(s, log);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "run.periodic");
    EXPECT_NE(std::string(e.what()).find("twice the interaction radius"), std::string::npos)
        << e.what();
  }
}
