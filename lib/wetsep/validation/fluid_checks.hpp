// The fluid validations as the tests and `wetsep bench --suite` measure them: the hydrostatic
// tank's pressure against rho g (H - z), and start-up Poiseuille flow against the series solution
// of Morris, Fox & Zhu (1997) (morris1997_channel_analytic.csv).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/scene/scene.hpp"

namespace wetsep {
class Simulation;
}
namespace wetsep::sph {
class FluidSystem;
}

namespace wetsep::validation {

struct HydrostaticError {
  double worst = 0.0;            // largest |p - p_ref| / p_ref over the probes
  double worst_z = 0.0;          // where (m)
  double worst_of_bottom = 0.0;  // largest |p - p_ref| / (rho0 g H)
  int probes = 0;
};

// Pressure at probes on the vertical line through (x, y) from 0.1 H to 0.8 H (every 0.05 H; at
// least 2 h below a surface at H), each a Shepard interpolation of the particles' pressure with
// the Wendland C2 kernel of the fluid's h, against rho0 g (H - z). wetsep::Error if a probe has
// no fluid around it.
HydrostaticError hydrostatic_pressure_error(const sph::FluidSystem& fluid, double x, double y,
                                            double level, double gravity);

// The tabulated velocity profiles of one flow of morris1997_channel_analytic.csv: time (as
// written in the file, "inf" for the steady state) -> (y / L, u in m/s).
using ChannelProfiles = std::map<std::string, std::vector<std::pair<double, double>>>;
ChannelProfiles read_channel_profiles(const std::string& path, const std::string& flow);

// Set cases/validation/poiseuille.toml to L / n: spacing L / n, a periodic box 10 x 8 spacings
// wide over the channel, the given end time. L is the fill's height.
void configure_poiseuille(Scene& scene, int n, double end_time);

// Advance an initialised Poiseuille simulation, comparing the profile (particle x-velocities
// averaged per lattice layer across the channel, zero at the plates) with the reference at each
// of `times` (linear in time between steps; "inf" at the end time): the relative L2 error at each.
std::map<std::string, double> poiseuille_errors(Simulation& sim, const ChannelProfiles& reference,
                                                int n, double end_time,
                                                const std::vector<std::string>& times);

}  // namespace wetsep::validation
