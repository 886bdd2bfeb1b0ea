// The pieces of a DEM contact, as pure functions of the pair state. This file is the model for
// adding a contact law: each piece (normal elastic + damping, tangential, rolling) is a small
// struct with static functions and no state. Two compositions of the pieces follow:
// evaluate_contact(), the readable reference with branches, on which the unit tests check the
// physics (Coulomb limit, history rotation, energy, antisymmetry); and contact_lane(), the same
// steps without branches, which the DEM runs for particle-particle and particle-wall contacts
// alike, in vectorised batches (dem/forces.cpp). A test holds the two equal to 1e-12
// (tests/unit/test_contact_laws.cpp); a change to one is a change to both. Pieces should be
// branch-free themselves (a select, not an `if`), or the batched loop stops vectorising.
//
// Conventions. n is the unit normal pointing from the partner (particle j or the wall) to particle
// i; overlap delta = r_i + r_j - |x_i - x_j| > 0 (walls: r_i - distance). v_rel is the velocity of
// i's contact point relative to the partner's, so the normal approach rate is
// delta_dot = -v_rel . n. The force returned acts on i; the partner feels its negative.
#pragma once

#include <cmath>
#include <vector>

#include "wetsep/core/registry.hpp"
#include "wetsep/core/types.hpp"
#include "wetsep/models/damping.hpp"

namespace wetsep {

// Mixed material parameters of one pair of materials (computed once per pair at set-up).
struct PairMaterial {
  double e_star = 0.0;  // E* = [(1-nu1^2)/E1 + (1-nu2^2)/E2]^-1 (rigid wall: second term 0)
  double g_star = 0.0;  // G* = [(2-nu1)/G1 + (2-nu2)/G2]^-1
  double restitution = 1.0;
  double friction = 0.0;          // Coulomb mu
  double rolling_friction = 0.0;  // mu_r
  double alpha_n = 0.0;  // normal damping constant of the chosen normal law (calibrated to e)
  double beta_t = 0.0;   // tangential damping factor: eta_t = beta_t sqrt(m* k_t)
  // Derived constants (set by finalize()): with the contact radius a = sqrt(R* delta),
  // Hertz eta_n = cn_damp sqrt(m* a) and Mindlin eta_t = ct_damp sqrt(m* a).
  double cn_damp = 0.0, ct_damp = 0.0;
  void finalize() {
    cn_damp = alpha_n * std::sqrt(4.0 / 3.0 * e_star);
    ct_damp = beta_t * std::sqrt(8.0 * g_star);
  }
  double k_linear = 0.0;        // linear law: normal spring, N/m
  double kt_ratio = 2.0 / 7.0;  // linear law: k_t / k_n
  bool clip_attractive = true;  // total normal force >= 0
};

// The state of one contact, as the caller sees it.
struct ContactGeometry {
  Vec3 n;          // unit normal (partner -> i)
  double overlap;  // > 0
  Vec3 v_rel;      // contact-point velocity of i relative to the partner
  Vec3 omega_rel;  // omega_i - omega_partner (rolling resistance)
  double r_eff;    // R* (wall: R_i)
  double m_eff;    // m* (wall: m_i)
};

struct ContactResult {
  Vec3 force = Vec3::Zero();           // on i, at the contact point
  Vec3 rolling_torque = Vec3::Zero();  // on i (the partner feels its negative)
  double fn = 0.0;                     // normal force magnitude after clipping
};

// ---------------------------------------------------------------------------------------------
// The time scale of contacts, which sets the DEM time step: computed per particle class (the
// smallest over the classes counts) by the normal law's time_scale().
struct TimeScaleInput {
  double radius;            // m, the class's smallest
  double density;           // kg/m^3
  double young, poisson;    // the class's material
  double linear_stiffness;  // N/m (the linear laws)
};

// Rayleigh time of a sphere (Li, Xu & Thornton 2005 form, see docs/models.md):
//   t_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766),  G = E / (2 (1 + nu)).
inline double rayleigh_time(double radius, double density, double young, double poisson) {
  const double g = young / (2.0 * (1.0 + poisson));
  return kPi * radius * std::sqrt(density / g) / (0.1631 * poisson + 0.8766);
}

// ---------------------------------------------------------------------------------------------
// Normal laws: elastic force, damping coefficient and the normal stiffness the tangential law
// may use; the time scale of their contacts (time_scale, named time_scale_name).
struct NormalForce {
  double elastic;  // N
  double eta;      // N s/m, damping coefficient (force = eta * delta_dot)
  double k;        // the law's stiffness constant (Hertz: k_n in N/m^1.5; linear: N/m)
  double a;        // contact radius sqrt(R* delta) (Hertz; 0 for the linear law)
  double sqrt_ma;  // sqrt(m* a), shared by the normal and tangential dashpots (Hertz)
};

// Hertz (1882) with Tsuji, Tanaka & Ishida (1992) damping:
//   F_n = k_n delta^(3/2) + eta_n delta_dot,   k_n = (4/3) E* sqrt(R*),
//   eta_n = alpha sqrt(m* k_n) delta^(1/4).
// For this law the restitution coefficient depends on alpha only (not on the impact speed);
// alpha is calibrated to the material's e by normal_damping_for_restitution() (damping.hpp), for
// the clipped or unclipped force as chosen (Tsuji's closed form alpha(e) holds only unclipped).
// Written with the contact radius a = sqrt(R* delta): k_n delta^(3/2) = (4/3) E* a delta and
// eta_n = alpha sqrt((4/3) E*) sqrt(m* a), which needs two square roots per contact.
struct HertzTsuji {
  static constexpr const char* name = "hertz";
  static constexpr const char* description =
      "Hertz (1882) elastic force with Tsuji et al. (1992) damping calibrated to the restitution";
  static constexpr NormalExponents exponents{1.5, 0.25};  // (the damping's calibration)
  static constexpr bool needs_linear_stiffness = false;
  static constexpr bool gives_contact_radius = true;  // NormalForce::a and ::sqrt_ma are set
  static constexpr const char* time_scale_name = "Rayleigh time";
  static double time_scale(const TimeScaleInput& s) {
    return rayleigh_time(s.radius, s.density, s.young, s.poisson);
  }
  static NormalForce force(const PairMaterial& p, double delta, double r_eff, double m_eff) {
    const double a = std::sqrt(r_eff * delta);
    const double sma = std::sqrt(m_eff * a);
    return {(4.0 / 3.0) * p.e_star * a * delta, p.cn_damp * sma, 0.0, a, sma};
  }
  // Elastic energy stored at overlap delta: (2/5) k_n delta^(5/2).
  static double energy(const PairMaterial& p, double delta, double r_eff) {
    const double kn = (4.0 / 3.0) * p.e_star * std::sqrt(r_eff);
    return 0.4 * kn * delta * delta * std::sqrt(delta);
  }
};

// Linear spring-dashpot (Cundall & Strack 1979): F_n = k delta + eta delta_dot,
// eta = alpha sqrt(m* k).
struct LinearSpringDashpot {
  static constexpr const char* name = "linear";
  static constexpr const char* description =
      "linear spring-dashpot (Cundall & Strack 1979), damping from restitution";
  static constexpr NormalExponents exponents{1.0, 0.0};
  static constexpr bool needs_linear_stiffness = true;  // contact.linear_stiffness
  static constexpr bool gives_contact_radius = false;
  // A fifth of the contact time of two equal spheres, t_c = pi sqrt(m* / k) with m* = m / 2,
  // so that rayleigh_fraction 0.2 gives t_c / 25.
  static constexpr const char* time_scale_name = "t_c / 5";
  static double time_scale(const TimeScaleInput& s) {
    const double r = s.radius;
    const double m = s.density * 4.0 / 3.0 * kPi * r * r * r;
    return kPi * std::sqrt(0.5 * m / s.linear_stiffness) / 5.0;
  }
  static NormalForce force(const PairMaterial& p, double delta, double /*r_eff*/, double m_eff) {
    return {p.k_linear * delta, p.alpha_n * std::sqrt(m_eff * p.k_linear), p.k_linear, 0.0, 0.0};
  }
  static double energy(const PairMaterial& p, double delta, double /*r_eff*/) {
    return 0.5 * p.k_linear * delta * delta;
  }
};

// ---------------------------------------------------------------------------------------------
// Tangential laws: stiffness k_t and dashpot eta_t of the tangential spring.
struct TangentialSpring {
  double k, eta;
};

// Mindlin & Deresiewicz (1953), no-slip stiffness k_t = 8 G* a with contact radius
// a = sqrt(R* delta), as in LIGGGHTS/LAMMPS "mindlin"; dashpot 2 sqrt(5/6) |beta| sqrt(m* k_t).
// With the linear normal law a is computed here.
struct Mindlin {
  static constexpr const char* name = "mindlin";
  static constexpr const char* description =
      "Mindlin & Deresiewicz (1953) no-slip spring k_t = 8 G* a with history, Coulomb limit";
  static constexpr bool active = true;
  template <class Normal>
  static TangentialSpring spring(const PairMaterial& p, const NormalForce& nf, double delta,
                                 double r_eff, double m_eff) {
    if constexpr (Normal::gives_contact_radius) {
      return {8.0 * p.g_star * nf.a, p.ct_damp * nf.sqrt_ma};
    } else {
      const double a = std::sqrt(r_eff * delta);
      return {8.0 * p.g_star * a, p.ct_damp * std::sqrt(m_eff * a)};
    }
  }
};
// Linear tangential spring k_t = ratio * k_n (with the linear normal law; with Hertz, k_n is
// taken as the tangent stiffness 2 E* a).
struct LinearTangential {
  static constexpr const char* name = "linear";
  static constexpr const char* description =
      "linear tangential spring k_t = ratio * k_n with history, Coulomb";
  static constexpr bool active = true;
  template <class Normal>
  static TangentialSpring spring(const PairMaterial& p, const NormalForce& nf, double /*delta*/,
                                 double /*r_eff*/, double m_eff) {
    // The linear normal law's stiffness is > 0 (checked when the model is set up).
    const double kn = Normal::gives_contact_radius ? 2.0 * p.e_star * nf.a : nf.k;
    const double kt = p.kt_ratio * kn;
    return {kt, p.beta_t * std::sqrt(m_eff * kt)};
  }
};
// Frictionless.
struct NoTangential {
  static constexpr const char* name = "none";
  static constexpr const char* description = "frictionless";
  static constexpr bool active = false;
  template <class Normal>
  static TangentialSpring spring(const PairMaterial&, const NormalForce&, double, double, double) {
    return {0.0, 0.0};
  }
};

// ---------------------------------------------------------------------------------------------
// Rolling resistance: constant directional torque (Ai, Chen, Rotter & Ooi 2011, model A),
//   M_r = -mu_r R* F_n omega_roll / |omega_roll|, omega_roll = rolling part of omega_rel.
// Below omega_reg the torque is scaled down linearly so it does not flip sign every step at rest.
struct RollingConstantTorque {
  static constexpr const char* name = "constant_torque";
  static constexpr const char* description =
      "constant directional torque mu_r R* F_n (Ai et al. 2011, model A)";
  static constexpr bool active = true;
  static Vec3 torque(const PairMaterial& p, const ContactGeometry& g, double fn) {
    return torque_components(p, g.r_eff, fn, g.n.x(), g.n.y(), g.n.z(), g.omega_rel.x(),
                             g.omega_rel.y(), g.omega_rel.z());
  }
  // The same without branches (a zero rolling rate gives a zero torque by itself).
  [[gnu::always_inline]] static Vec3 torque_components(const PairMaterial& p, double r_eff,
                                                       double fn, double nx, double ny, double nz,
                                                       double ox, double oy, double oz) {
    const double on = ox * nx + oy * ny + oz * nz;
    const double wx = ox - on * nx, wy = oy - on * ny, wz = oz - on * nz;
    const double wn = std::sqrt(wx * wx + wy * wy + wz * wz);
    constexpr double omega_reg = 1e-3;  // rad/s
    const double c = -p.rolling_friction * r_eff * fn / (wn > omega_reg ? wn : omega_reg);
    return Vec3(c * wx, c * wy, c * wz);
  }
};
struct NoRolling {
  static constexpr const char* name = "none";
  static constexpr const char* description = "no rolling resistance";
  static constexpr bool active = false;
  static Vec3 torque(const PairMaterial&, const ContactGeometry&, double) { return Vec3::Zero(); }
};

// ---------------------------------------------------------------------------------------------
// The registry: the pieces of each family, in the order the docs list them. The contact-model
// registry (contact_model_registry()), the case file's choices (scene/schema.cpp) and the DEM's
// dispatch over every combination (SolidSystem::select_forces) are generated from these lists: a
// new piece is a struct above with its name, description and traits, and one entry here.
using NormalLaws = Pieces<HertzTsuji, LinearSpringDashpot>;
using TangentialLaws = Pieces<Mindlin, LinearTangential, NoTangential>;
using RollingLaws = Pieces<NoRolling, RollingConstantTorque>;

// The pieces of the three families as one table (the docs' and the tests' view).
struct ContactModelInfo {
  const char* family;  // normal | tangential | rolling
  const char* name;
  const char* description;
};
const std::vector<ContactModelInfo>& contact_model_registry();

// ---------------------------------------------------------------------------------------------
// One contact (the reference form): normal force, tangential spring with history and Coulomb
// limit, rolling torque.
// `xi` is the tangential spring displacement kept per contact (the history). Each step it is
// first rotated onto the current tangent plane, keeping its length, so that it stays consistent
// when the contact plane turns (LAMMPS' granular "history" update), then incremented by v_t dt.
// Written so that swapping i and j negates the force exactly (momentum is conserved to round-off
// in gather loops, where each side computes the pair itself).
template <class Normal, class Tangential, class Rolling>
[[gnu::always_inline]] inline ContactResult evaluate_contact(const PairMaterial& p,
                                                             const ContactGeometry& g, Vec3& xi,
                                                             double dt) {
  ContactResult out;
  const double vn = g.v_rel.dot(g.n);  // < 0 when approaching
  const NormalForce nf = Normal::force(p, g.overlap, g.r_eff, g.m_eff);
  double fn = nf.elastic - nf.eta * vn;
  if (p.clip_attractive && fn < 0.0) fn = 0.0;
  out.fn = fn;
  out.force = fn * g.n;

  if constexpr (Tangential::active) {
    const Vec3 vt = g.v_rel - vn * g.n;
    // Rotate the history onto the tangent plane, keeping its magnitude.
    const double xi2 = xi.squaredNorm();
    if (xi2 > 0.0) {
      const Vec3 xp = xi - xi.dot(g.n) * g.n;
      const double xp2 = xp.squaredNorm();
      xi = xp2 > 0.0 ? Vec3(xp * std::sqrt(xi2 / xp2)) : Vec3(Vec3::Zero());
    }
    xi += vt * dt;
    const TangentialSpring spring =
        Tangential::template spring<Normal>(p, nf, g.overlap, g.r_eff, g.m_eff);
    const double kt = spring.k, eta_t = spring.eta;
    Vec3 ft = -kt * xi - eta_t * vt;
    const double ft_max = p.friction * fn;
    const double ft2 = ft.squaredNorm();
    if (ft2 > ft_max * ft_max) {
      // Sliding: Coulomb limit; the spring is set to what the limited force implies.
      ft *= ft_max / std::sqrt(ft2);
      xi = kt > 0.0 ? Vec3(-(ft + eta_t * vt) / kt) : Vec3(Vec3::Zero());
    }
    out.force += ft;
  }
  if constexpr (Rolling::active) out.rolling_torque = Rolling::torque(p, g, fn);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The same contact as evaluate_contact(), written on scalar components without branches (each
// `if` is a select; square roots and divisions are evaluated on safe values in every lane), so
// that a loop over many contacts vectorises: the DEM evaluates its particle-particle and wall
// contacts in batches with it (dem/forces.cpp). It takes the unit normal n, the overlap, the
// contact-point velocity v_rel and omega_rel as evaluate_contact() does, and returns the force on
// i, ft x n (the torque on i is -r_i n x ft = r_i (ft x n)) and, with rolling resistance, the
// rolling torque on i. The history xi is updated in place. Equal to evaluate_contact() to
// round-off (tests/unit/test_contact_laws.cpp).
struct LaneContact {
  double fx, fy, fz;  // force on i
  double cx, cy, cz;  // ft x n
  double mx, my, mz;  // rolling torque on i (0 without rolling resistance)
};
template <class Normal, class Tangential, class Rolling>
[[gnu::always_inline]] inline LaneContact contact_lane(const PairMaterial& p, double nx, double ny,
                                                       double nz, double overlap, double vx,
                                                       double vy, double vz, double omx, double omy,
                                                       double omz, double r_eff, double m_eff,
                                                       double& xix, double& xiy, double& xiz,
                                                       double dt) {
  const double vn = vx * nx + vy * ny + vz * nz;
  const NormalForce nf = Normal::force(p, overlap, r_eff, m_eff);
  double fn = nf.elastic - nf.eta * vn;
  fn = (p.clip_attractive & (fn < 0.0)) ? 0.0 : fn;
  LaneContact out{fn * nx, fn * ny, fn * nz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  if constexpr (Tangential::active) {
    const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
    // The history rotated onto the tangent plane, keeping its length, then incremented.
    const double xi2 = xix * xix + xiy * xiy + xiz * xiz;
    const double xn = xix * nx + xiy * ny + xiz * nz;
    const double xpx = xix - xn * nx, xpy = xiy - xn * ny, xpz = xiz - xn * nz;
    const double xp2 = xpx * xpx + xpy * xpy + xpz * xpz;
    const double keep_all = std::sqrt(xi2 / (xp2 > 0.0 ? xp2 : 1.0));
    const double keep = xp2 > 0.0 ? keep_all : 0.0;
    double ex = xpx * keep + vtx * dt, ey = xpy * keep + vty * dt, ez = xpz * keep + vtz * dt;
    const TangentialSpring spring =
        Tangential::template spring<Normal>(p, nf, overlap, r_eff, m_eff);
    const double kt = spring.k, eta_t = spring.eta;
    double ftx = -kt * ex - eta_t * vtx, fty = -kt * ey - eta_t * vty, ftz = -kt * ez - eta_t * vtz;
    const double ft_max = p.friction * fn;
    const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
    // Sliding: Coulomb limit; the spring is set to what the limited force implies.
    const bool slide = ft2 > ft_max * ft_max;
    // 1/|ft| and 1/kt from one division.
    const double ft_len = std::sqrt(ft2 > 0.0 ? ft2 : 1.0), kt_safe = kt > 0.0 ? kt : 1.0;
    const double inv_both = 1.0 / (ft_len * kt_safe);
    const double scale = slide ? ft_max * (inv_both * kt_safe) : 1.0;
    ftx *= scale;
    fty *= scale;
    ftz *= scale;
    const double inv_kt = kt > 0.0 ? -(inv_both * ft_len) : 0.0;
    xix = slide ? (ftx + eta_t * vtx) * inv_kt : ex;
    xiy = slide ? (fty + eta_t * vty) * inv_kt : ey;
    xiz = slide ? (ftz + eta_t * vtz) * inv_kt : ez;
    out.fx += ftx;
    out.fy += fty;
    out.fz += ftz;
    out.cx = fty * nz - ftz * ny;
    out.cy = ftz * nx - ftx * nz;
    out.cz = ftx * ny - fty * nx;
  }
  if constexpr (Rolling::active) {
    const Vec3 m = Rolling::torque_components(p, r_eff, fn, nx, ny, nz, omx, omy, omz);
    out.mx = m.x();
    out.my = m.y();
    out.mz = m.z();
  } else {
    (void)omx, (void)omy, (void)omz;
  }
  return out;
}

// A particle pair in the same form: from the centre-line vector d = x_i - x_j with d2 = |d|^2,
// the radii and masses, dv = v_i - v_j, w = r_i omega_i + r_j omega_j and omega_rel.
template <class Normal, class Tangential, class Rolling>
[[gnu::always_inline]] inline LaneContact evaluate_contact_lane(
    const PairMaterial& p, double dx, double dy, double dz, double d2, double ri, double rj,
    double mi, double mj, double dvx, double dvy, double dvz, double wx, double wy, double wz,
    double omx, double omy, double omz, double& xix, double& xiy, double& xiz, double dt) {
  const double inv = 1.0 / std::sqrt(d2);
  const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
  const double rs = ri + rj;
  // v_rel = dv - w x n
  const double vx = dvx - (wy * nz - wz * ny);
  const double vy = dvy - (wz * nx - wx * nz);
  const double vz = dvz - (wx * ny - wy * nx);
  const double ms = mi + mj;
  const double inv_sums = 1.0 / (rs * ms);  // R* and m* from one division
  return contact_lane<Normal, Tangential, Rolling>(p, nx, ny, nz, rs - d2 * inv, vx, vy, vz, omx,
                                                   omy, omz, ri * rj * ms * inv_sums,
                                                   mi * mj * rs * inv_sums, xix, xiy, xiz, dt);
}

}  // namespace wetsep
