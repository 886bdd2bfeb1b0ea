// The SPH pair terms as the fluid's pair loop evaluates them (the paper's eq. 1-2): continuity
// for the superficial density, the pressure force (density or volume form), the Morris et al.
// (1997) viscous force, Monaghan's artificial viscosity and the delta-SPH density diffusion
// (Molteni & Colagrossi 2009, Fourtakas et al. 2019), summed over a batch of one particle's
// neighbours by one loop without branches that the compiler vectorises. This is the one form
// of each term: FluidSystem's pair loop calls it, and the unit tests check the physics on it
// (tests/unit/test_sph_physics.cpp: the Morris Laplacian and the continuity divergence of known
// fields; tests/unit/test_sph_pair_loop.cpp: the whole loop against a direct sum over all pairs).
#pragma once

#include <cmath>

#include "wetsep/core/types.hpp"
#include "wetsep/models/diffusion.hpp"
#include "wetsep/sph/physics.hpp"
#include "wetsep/sph/terms.hpp"

namespace wetsep::sph {

// The lanes of the fluid pair loop: a batch of one particle's neighbours within the support
// (index, separation) and their data, as arrays the vectorised loops read (compute_impl).
constexpr int kFluidLanes = 64;
struct alignas(64) FluidLanes {
  static constexpr int size = kFluidLanes;  // (what the pair driver fills per batch)
  int j[kFluidLanes];
  double rx[kFluidLanes], ry[kFluidLanes], rz[kFluidLanes], r2[kFluidLanes];
  double ux[kFluidLanes], uy[kFluidLanes], uz[kFluidLanes];  // u_ab (walls: against the ghost)
  double wx[kFluidLanes], wy[kFluidLanes], wz[kFluidLanes];  // walls: u_a - v_wall
  double m[kFluidLanes], rho[kFluidLanes], inv_rho[kFluidLanes], pterm[kFluidLanes];
  double rho_true[kFluidLanes];
  double xh[kFluidLanes], diff[kFluidLanes];  // Fourtakas: x of the series, and the term
};

// What the pair terms of particle a need besides its neighbours' lanes.
struct PairConstants {
  double rhoa, inv_rhoa, pa, pa_term, rho_true_a, epsa;  // particle a
  double eta2, nu, alpha_c, diff_coef, rho0, inv_b, inv_gamma;
  Vec3 g_hydro;
  // Against walls (fluid.wall_artificial_viscosity): the artificial viscosity's coefficient and
  // the velocity it sees, av_ghost (u_a - ghost) + av_wall (u_a - v_wall): no-slip 1, 0; free
  // slip 0, 1; none: alpha_wall 0.
  double alpha_wall = 0.0, av_ghost = 1.0, av_wall = 0.0;
};

// Particle a's sums over the pairs: d rho_bar / dt, the viscous and the pressure accelerations.
struct PairSums {
  double drho = 0.0, ax = 0.0, ay = 0.0, az = 0.0, px = 0.0, py = 0.0, pz = 0.0;
  void add(double d, double x, double y, double z, double qx, double qy, double qz) {
    drho += d;
    ax += x, ay += y, az += z;
    px += qx, py += qy, pz += qz;
  }
};

// The pair terms of the lanes [0, n) of a batch (FluidLanes), summed into s by one loop without
// branches that the compiler vectorises (partial sums per vector lane, added at the end: the
// order of the additions is that of the vector width, fixed for a build). The choices are
// template arguments: a select on a run-time bool stops the vectoriser.
// For wall particles (kWall): continuity against the wall's velocity (wx, wy, wz), the Morris
// term against the no-slip ghost velocity (ux, uy, uz), the artificial viscosity as
// PairConstants' alpha_wall, av_ghost and av_wall say; m is the
// wet-weighted mass and rho_true the wet-weighted volume; no diffusion. Diffusion is an entry of
// the diffusion registry (models/diffusion.hpp), whose traits choose the density terms.
// kTerms (terms::) leaves terms out for the profile; a step evaluates them all.
template <bool kWall, bool kVolumeForm, class Diffusion, unsigned kTerms = terms::kAll, class G>
void pair_terms(FluidLanes& L, int n, const G& grad_f, const PairConstants& c, PairSums& s) {
  static_assert(!kWall || !Diffusion::active, "no diffusion against walls");
  static_assert(!Diffusion::active || (kTerms & terms::kDiffusion), "diffusion left out");
  constexpr bool kCont = (kTerms & terms::kContinuity) != 0,
                 kPres = (kTerms & terms::kPressure) != 0;
  constexpr bool kVisc = (kTerms & terms::kViscous) != 0, kArt = (kTerms & terms::kArtificial) != 0;
  const double rhoa = c.rhoa, inv_rhoa = c.inv_rhoa, pa = c.pa, pa_term = c.pa_term;
  const double rho_true_a = c.rho_true_a, epsa = c.epsa, eta2 = c.eta2, nu = c.nu;
  const double alpha_c = c.alpha_c, diff_coef = c.diff_coef, rho0 = c.rho0, inv_b = c.inv_b;
  const double inv_gamma = c.inv_gamma;
  [[maybe_unused]] const double alpha_w = c.alpha_wall, av_g = c.av_ghost, av_w = c.av_wall;
  const double ghx = c.g_hydro.x(), ghy = c.g_hydro.y(), ghz = c.g_hydro.z();
  double drho = 0.0, ax = 0.0, ay = 0.0, az = 0.0, px = 0.0, py = 0.0, pz = 0.0;
#pragma omp simd reduction(+ : drho, ax, ay, az, px, py, pz)
  for (int q = 0; q < n; ++q) {
    const double r2 = L.r2[q], rx = L.rx[q], ry = L.ry[q], rz = L.rz[q];
    const double fk = grad_f.lane(std::sqrt(r2));
    const double gx = fk * rx, gy = fk * ry, gz = fk * rz;
    const double rgw = fk * r2;
    const double ux = L.ux[q], uy = L.uy[q], uz = L.uz[q];
    const double m = L.m[q], inv_rho = L.inv_rho[q];
    // One division: 1 / ((r^2 + eta^2) (rho_a + rho_b)) gives both denominators.
    const double rho_sum = rhoa + L.rho[q];
    const double d = 1.0 / ((r2 + eta2) * rho_sum);
    [[maybe_unused]] const double inv_q = d * rho_sum;
    double dr = 0.0;  // continuity
    if constexpr (kCont && kWall)
      dr = m * (L.wx[q] * gx + L.wy[q] * gy + L.wz[q] * gz);
    else if constexpr (kCont)
      dr = m * (ux * gx + uy * gy + uz * gz);
    else if constexpr (kTerms == 0u)
      dr = r2 + gx + gy + gz;  // (the walk alone: its distances and kernel gradients)
    if constexpr (kPres) {
      double pc;
      if constexpr (kVolumeForm && kWall)
        pc = L.rho_true[q] * (pa + L.pterm[q]) * inv_rhoa;
      else if constexpr (kVolumeForm)
        pc = m * inv_rho * (pa + L.pterm[q]) * inv_rhoa;
      else
        pc = m * (pa_term + L.pterm[q]);
      px -= pc * gx;
      py -= pc * gy;
      pz -= pc * gz;
    }
    // Morris, and the artificial viscosity of approaching pairs.
    if constexpr (kVisc && kArt && kWall) {
      const double ur = (av_g * ux + av_w * L.wx[q]) * rx + (av_g * uy + av_w * L.wy[q]) * ry +
                        (av_g * uz + av_w * L.wz[q]) * rz;
      const double sa = ur < 0.0 ? m * alpha_w * ur * 2.0 * d : 0.0;
      const double sv = m * nu * (inv_rhoa + inv_rho) * rgw * inv_q;
      ax += sv * ux + sa * gx;
      ay += sv * uy + sa * gy;
      az += sv * uz + sa * gz;
    } else if constexpr (kVisc && kArt) {
      const double ur = ux * rx + uy * ry + uz * rz;
      const double sa = ur < 0.0 ? m * alpha_c * ur * 2.0 * d : 0.0;
      const double sv = m * nu * (inv_rhoa + inv_rho) * rgw * inv_q;
      ax += sv * ux + sa * gx;
      ay += sv * uy + sa * gy;
      az += sv * uz + sa * gz;
    } else if constexpr (kVisc) {
      const double sv = m * nu * (inv_rhoa + inv_rho) * rgw * inv_q;
      ax += sv * ux;
      ay += sv * uy;
      az += sv * uz;
    }
    if constexpr (Diffusion::active) {
      // On the true density rho = rho_bar / eps: a varying fluid fraction is not a density
      // difference to diffuse away. The rate of rho_bar is eps_a times that of rho. Fourtakas:
      // less the hydrostatic density difference between b and a (by the series; the rare
      // larger differences are corrected after this loop).
      double dd = (L.rho_true[q] - rho_true_a) * epsa;
      if constexpr (Diffusion::hydrostatic_part) {
        const double xh = rho0 * -(ghx * rx + ghy * ry + ghz * rz) * inv_b;
        dd -= epsa * rho0 * tait_density_ratio_series(xh, inv_gamma);
        L.xh[q] = xh;
      }
      const double diff = diff_coef * dd * rgw * inv_q * m * inv_rho;
      L.diff[q] = diff;
      dr -= diff;
    }
    drho += dr;
  }
  if constexpr (Diffusion::hydrostatic_part)
    for (int q = 0; q < n; ++q)
      if (std::abs(L.xh[q]) > 0.01) {  // beyond the series' range: std::pow
        const double r2 = L.r2[q];
        const double rgw = grad_f.lane(std::sqrt(r2)) * r2;
        const double inv_q = 1.0 / (r2 + eta2);
        const double dd = (L.rho_true[q] - rho_true_a) * epsa -
                          epsa * rho0 * tait_density_ratio_minus_one(L.xh[q], inv_gamma);
        drho -= diff_coef * dd * rgw * inv_q * L.m[q] * L.inv_rho[q] - L.diff[q];
      }
  s.add(drho, ax, ay, az, px, py, pz);
}

}  // namespace wetsep::sph
