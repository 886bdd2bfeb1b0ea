// The contact-model registry and the case-file schema name the same models, and every
// combination the schema allows builds a DEM system.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_system.hpp"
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
