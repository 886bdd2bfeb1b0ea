#include "wetsep/models/kernels.hpp"

#include "wetsep/core/error.hpp"

namespace wetsep::sph {

const std::vector<KernelInfo>& kernel_registry() {
  static const std::vector<KernelInfo> registry = [] {
    std::vector<KernelInfo> r;
    for_each_piece(Kernels{}, [&](auto k) {
      using K = typename decltype(k)::type;
      r.push_back({K::name, K::description, &K::w, &K::f, K::support});
    });
    return r;
  }();
  return registry;
}

const KernelInfo& kernel(const std::string& name) {
  std::string names;
  for (const auto& k : kernel_registry()) {
    if (name == k.name) return k;
    names += (names.empty() ? "" : ", ") + std::string(k.name);
  }
  throw Error("unknown SPH kernel '" + name + "' (known: " + names + ")");
}

}  // namespace wetsep::sph
