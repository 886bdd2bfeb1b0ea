// Density diffusion of the SPH continuity equation (delta-SPH), and its registry. A diffusion
// adds to d rho_a / dt the term
//   - 2 delta h c0 sum_b (rho_b - rho_a - D_ab) (r_ab . grad W_ab) / (r^2 + eta^2) m_b / rho_b,
// on the true densities rho = rho_bar / eps, where D_ab is the hydrostatic density difference
// between b and a that the term must leave alone (zero for Molteni & Colagrossi). The pair loop
// (sph/pair_terms.hpp) compiles one variant per entry from its traits:
//   active                 the term is there at all
//   hydrostatic_part       D_ab = rho0 [(1 + rho0 g . r_ba / B)^(1/gamma) - 1] is removed
#pragma once

#include "wetsep/core/registry.hpp"

namespace wetsep::sph {

struct NoDiffusion {
  static constexpr const char* name = "none";
  static constexpr const char* description = "no density diffusion";
  static constexpr bool active = false;
  static constexpr bool hydrostatic_part = false;
};

// Molteni & Colagrossi (2009): the density differences diffuse, hydrostatic ones included (near
// a free surface they pull the density profile off the hydrostatic one).
struct MolteniColagrossi {
  static constexpr const char* name = "molteni_colagrossi";
  static constexpr const char* description = "Molteni & Colagrossi (2009) delta-SPH";
  static constexpr bool active = true;
  static constexpr bool hydrostatic_part = false;
};

// Fourtakas et al. (2019): the hydrostatic density difference is taken out first, so a fluid at
// rest under gravity keeps its hydrostatic profile.
struct Fourtakas {
  static constexpr const char* name = "fourtakas";
  static constexpr const char* description =
      "Fourtakas et al. (2019) delta-SPH, hydrostatic part removed";
  static constexpr bool active = true;
  static constexpr bool hydrostatic_part = true;
};

using Diffusions = Pieces<NoDiffusion, MolteniColagrossi, Fourtakas>;

}  // namespace wetsep::sph
