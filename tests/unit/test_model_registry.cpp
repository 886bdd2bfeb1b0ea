// The contact-model registry and the case-file schema name the same models, and every
// combination the schema allows builds a DEM system.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/coupling/drag.hpp"
#include "wetsep/dem/solid_system.hpp"
#include "wetsep/scene/schema.hpp"
#include "wetsep/sph/kernels.hpp"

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

// The kernels and drag laws the registries hold are exactly what the case file accepts.
TEST(ModelRegistry, KernelsAndDragLawsAreTheSchemasChoices) {
  std::set<std::string> kernels, drags;
  for (const auto& k : sph::kernel_registry()) kernels.insert(k.name);
  for (const auto& d : coupling::drag_law_registry()) drags.insert(d.name);
  EXPECT_EQ(kernels, choices_of("fluid.kernel"));
  EXPECT_EQ(drags, choices_of("coupling.drag"));
  EXPECT_GE(kernels.size(), 2u);
  EXPECT_GE(drags.size(), 2u);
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
  for (const auto& n : names) EXPECT_NE(doc.find("`" + n + "`"), std::string::npos) << n;
}
