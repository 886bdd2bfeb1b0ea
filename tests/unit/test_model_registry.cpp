// The registries (lib/wetsep/models/) and the case-file schema name the same models (the schema
// reads them from the registries), every combination the schema allows builds a DEM system, and
// the case-file reference names every registered model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_system.hpp"
#include "wetsep/models/contact.hpp"
#include "wetsep/models/diffusion.hpp"
#include "wetsep/models/drag.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/scene/schema.hpp"

using namespace wetsep;

TEST(ModelRegistry, SchemaChoicesEqualRegistryNames) {
  for (const std::string family : {"normal", "tangential", "rolling"}) {
    std::set<std::string> registry;
    for (const auto& m : contact_model_registry())
      if (m.family == family) registry.insert(m.name);
    const auto& choices = schema::key("contact." + family).choices;
    const std::set<std::string> schema(choices.begin(), choices.end());
    EXPECT_EQ(registry, schema) << family;
  }
}

TEST(ModelRegistry, EveryAllowedCombinationBuilds) {
  Material m;
  m.name = "m";
  for (const auto& n : schema::key("contact.normal").choices)
    for (const auto& t : schema::key("contact.tangential").choices)
      for (const auto& r : schema::key("contact.rolling").choices) {
        ContactModel model;
        model.normal = n;
        model.tangential = t;
        model.rolling = r;
        model.linear_stiffness = 1e4;
        EXPECT_NO_THROW(SolidSystem(model, {m}, {}, Vec3::Zero(), Box{Vec3::Zero(), Vec3::Ones()}))
            << n << " " << t << " " << r;
      }
  ContactModel bad;
  bad.normal = "hooke";
  EXPECT_THROW(SolidSystem(bad, {m}, {}, Vec3::Zero(), Box{Vec3::Zero(), Vec3::Ones()}), Error);
}

namespace {
std::set<std::string> choices_of(const char* path) {
  const auto& c = schema::key(path).choices;
  return {c.begin(), c.end()};
}
std::string read_text(const std::string& path) {
  std::ifstream f(path);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
}  // namespace

// The kernels, density diffusions and drag laws the registries hold are exactly what the case
// file accepts.
TEST(ModelRegistry, KernelsDiffusionsAndDragLawsAreTheSchemasChoices) {
  std::set<std::string> kernels, drags, diffusions;
  for (const auto& k : sph::kernel_registry()) kernels.insert(k.name);
  for (const auto& d : coupling::drag_law_registry()) drags.insert(d.name);
  for (const auto& d : piece_names(sph::Diffusions{})) diffusions.insert(d);
  EXPECT_EQ(kernels, choices_of("fluid.kernel"));
  EXPECT_EQ(drags, choices_of("coupling.drag"));
  EXPECT_EQ(diffusions, choices_of("fluid.density_diffusion"));
  EXPECT_GE(kernels.size(), 2u);
  EXPECT_GE(drags.size(), 2u);
  EXPECT_EQ(diffusions.size(), 3u);
}

// The dispatch from a name to its piece: the position in the list, nothing for an unknown name.
TEST(ModelRegistry, NamesFindTheirPieces) {
  EXPECT_EQ(piece_index(NormalLaws{}, "hertz"), 0);
  EXPECT_EQ(piece_index(NormalLaws{}, "linear"), 1);
  EXPECT_EQ(piece_index(NormalLaws{}, "hooke"), -1);
  EXPECT_EQ(piece_index(sph::Diffusions{}, "fourtakas"), 2);
  std::string seen;
  with_piece(sph::Diffusions{}, 1, [&](auto p) { seen = decltype(p)::type::name; });
  EXPECT_EQ(seen, "molteni_colagrossi");
  seen.clear();
  with_piece(sph::Diffusions{}, 3, [&](auto p) { seen = decltype(p)::type::name; });
  EXPECT_EQ(seen, "");
}

// Each normal law's time scale for the time step: Hertz's is the Rayleigh time, the linear
// spring's a fifth of the contact time pi sqrt(m* / k) of two equal spheres, which it must equal
// when integrated: the half period of m* x'' = -k x.
TEST(ModelRegistry, NormalLawsGiveTheirContactTimeScale) {
  const TimeScaleInput s{0.002, 1000.0, 1e7, 0.3, 500.0};
  EXPECT_DOUBLE_EQ(HertzTsuji::time_scale(s), rayleigh_time(0.002, 1000.0, 1e7, 0.3));
  const double m = 1000.0 * 4.0 / 3.0 * kPi * 0.002 * 0.002 * 0.002;
  // The contact of two spheres: m* x'' = -k x from x = 0, x' = 1 until x returns to 0.
  const double m_eff = 0.5 * m, k = 500.0, dt = 1e-7;
  double x = 0.0, v = 1.0, t = 0.0;
  do {
    v -= dt * k / m_eff * x;
    x += dt * v;
    t += dt;
  } while (x > 0.0);
  const double tc = LinearSpringDashpot::time_scale(s) * 5.0;
  std::printf("linear contact time: integrated %.6e s, time_scale x 5 = %.6e s\n", t, tc);
  EXPECT_NEAR(t, tc, 2.0 * dt);
}

// Every registered model is named in the case-file reference (docs/case_reference.md, generated
// from the schema by `wetsep docs`): a model added to a registry but not to the schema, or the
// docs not made again, fails here.
TEST(ModelRegistry, EveryRegisteredModelIsInTheCaseReference) {
  const std::string doc = read_text(std::string(WETSEP_SOURCE_DIR) + "/docs/case_reference.md");
  ASSERT_FALSE(doc.empty());
  std::vector<std::string> names;
  for (const auto& m : contact_model_registry()) names.push_back(m.name);
  for (const auto& k : sph::kernel_registry()) names.push_back(k.name);
  for (const auto& d : coupling::drag_law_registry()) names.push_back(d.name);
  for (const auto& d : piece_names(sph::Diffusions{})) names.push_back(d);
  for (const auto& n : names) EXPECT_NE(doc.find("`" + n + "`"), std::string::npos) << n;
}
