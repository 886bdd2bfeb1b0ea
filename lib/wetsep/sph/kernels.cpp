#include "wetsep/sph/kernels.hpp"

#include "wetsep/core/error.hpp"

namespace wetsep::sph {

const std::vector<KernelInfo>& kernel_registry() {
  static const std::vector<KernelInfo> registry = {
      {"wendland_c2", "Wendland (1995) C2, support 2h (default)", &WendlandC2::w, &WendlandC2::f,
       2.0},
      {"cubic_spline", "cubic B-spline (Monaghan & Lattanzio 1985), support 2h", &CubicSpline::w,
       &CubicSpline::f, 2.0},
  };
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
