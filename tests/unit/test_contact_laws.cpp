// Contact-law pieces on their own: damping calibration against the Tsuji table, exact
// antisymmetry of a pair, the Coulomb limit, the tangential history following a turning contact
// plane, and the elastic force as minus the derivative of the elastic energy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "support/reference.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/models/contact.hpp"
#include "wetsep/models/damping.hpp"

using namespace wetsep;

TEST(Damping, RestitutionOfTsujiDampingMatchesReferenceTable) {
  const test::Table t = test::read_table("tsuji_damping_alpha_vs_e.csv");
  ASSERT_GT(t.rows.size(), 5u);
  double worst = 0.0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const double alpha = t.num(r, "alpha");
    const double e_free = restitution_for_damping(alpha, HertzTsuji::exponents, false);
    const double e_clip = restitution_for_damping(alpha, HertzTsuji::exponents, true);
    worst = std::max(
        {worst, std::abs(e_free - t.num(r, "e_noclamp")), std::abs(e_clip - t.num(r, "e_clamp"))});
    EXPECT_NEAR(e_free, t.num(r, "e_noclamp"), 2e-4) << "alpha " << alpha;
    EXPECT_NEAR(e_clip, t.num(r, "e_clamp"), 2e-4) << "alpha " << alpha;
  }
  std::printf("[damping] e(alpha) vs tsuji_damping_alpha_vs_e.csv: max abs err %.2e\n", worst);
}

TEST(Damping, CalibrationInvertsRestitutionAndMatchesClosedFormUnclipped) {
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    for (bool clip : {false, true})
      for (NormalExponents law : {HertzTsuji::exponents, LinearSpringDashpot::exponents}) {
        const double a = normal_damping_for_restitution(e, law, clip);
        EXPECT_NEAR(restitution_for_damping(a, law, clip), e, 1e-6);
      }
    // Unclipped Hertz: the closed form of Tsuji's constant.
    EXPECT_NEAR(normal_damping_for_restitution(e, HertzTsuji::exponents, false),
                tsuji_alpha_closed_form(e), 2e-3 * tsuji_alpha_closed_form(e) + 1e-4);
  }
  // Clipping the attractive force raises e, so more damping is needed for the same e.
  EXPECT_GT(normal_damping_for_restitution(0.5, HertzTsuji::exponents, true),
            normal_damping_for_restitution(0.5, HertzTsuji::exponents, false));
  EXPECT_EQ(normal_damping_for_restitution(1.0, HertzTsuji::exponents, true), 0.0);
  EXPECT_THROW(normal_damping_for_restitution(0.0, HertzTsuji::exponents, true), Error);
  EXPECT_THROW(normal_damping_for_restitution(1.2, HertzTsuji::exponents, true), Error);
}

namespace {
PairMaterial steel_like(double mu) {
  PairMaterial p;
  p.e_star = 1e9;
  p.g_star = 4e8;
  p.friction = mu;
  p.alpha_n = 0.4;
  p.beta_t = 0.3;
  p.finalize();
  return p;
}
ContactGeometry geometry(const Vec3& n, double overlap, const Vec3& v_rel) {
  ContactGeometry g;
  g.n = n;
  g.overlap = overlap;
  g.v_rel = v_rel;
  g.omega_rel = Vec3(0.3, -2.0, 1.0);
  g.r_eff = 1e-3;
  g.m_eff = 2e-5;
  return g;
}
}  // namespace

TEST(ContactLaw, SwappingThePairNegatesTheForceExactly) {
  const PairMaterial p = steel_like(0.4);
  const Vec3 n = Vec3(0.3, -0.5, 0.8).normalized();
  Vec3 xi_ij(1e-7, 2e-7, -1e-7), xi_ji = -xi_ij;
  for (int step = 0; step < 50; ++step) {
    const Vec3 v(0.01 * std::sin(step), -0.02, 0.005 * step);
    const ContactGeometry gij = geometry(n, 1e-6 * (1 + step % 7), v);
    ContactGeometry gji = gij;
    gji.n = -n;
    gji.v_rel = -v;
    gji.omega_rel = -gij.omega_rel;
    const auto a =
        evaluate_contact<HertzTsuji, Mindlin, RollingConstantTorque>(p, gij, xi_ij, 1e-6);
    const auto b =
        evaluate_contact<HertzTsuji, Mindlin, RollingConstantTorque>(p, gji, xi_ji, 1e-6);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(a.force[c], -b.force[c]);
      EXPECT_EQ(xi_ij[c], -xi_ji[c]);
      EXPECT_EQ(a.rolling_torque[c], -b.rolling_torque[c]);
    }
  }
}

TEST(ContactLaw, CoulombLimitHoldsWhileSliding) {
  const double mu = 0.3;
  const PairMaterial p = steel_like(mu);
  const Vec3 n = Vec3::UnitZ();
  Vec3 xi = Vec3::Zero();
  bool slid = false;
  for (int step = 0; step < 2000; ++step) {
    const ContactGeometry g = geometry(n, 2e-6, Vec3(0.05, 0.0, 0.0));
    const auto r = evaluate_contact<HertzTsuji, Mindlin, NoRolling>(p, g, xi, 1e-6);
    const Vec3 ft = r.force - r.fn * n;
    EXPECT_LE(ft.norm(), mu * r.fn * (1 + 1e-12));
    EXPECT_LT(ft.x(), 0.0) << "friction opposes the sliding";
    if (ft.norm() > 0.999 * mu * r.fn) slid = true;
  }
  EXPECT_TRUE(slid) << "the test must reach the sliding regime";
}

TEST(ContactLaw, TangentialHistoryFollowsTheTurningContactPlane) {
  // A stuck contact whose normal turns: the spring stays in the tangent plane with its length.
  const PairMaterial p = steel_like(10.0);
  Vec3 xi(2e-7, 0.0, 0.0);
  for (int step = 1; step <= 100; ++step) {
    const double a = 0.01 * step;
    const Vec3 n(std::sin(a), 0.0, std::cos(a));
    const ContactGeometry g = geometry(n, 2e-6, Vec3::Zero());
    evaluate_contact<HertzTsuji, Mindlin, NoRolling>(p, g, xi, 1e-6);
    EXPECT_NEAR(xi.dot(n), 0.0, 1e-20);
    EXPECT_NEAR(xi.norm(), 2e-7, 1e-18);
  }
}

TEST(ContactLaw, HertzElasticForceIsMinusEnergyDerivative) {
  const PairMaterial p = steel_like(0.0);
  for (double d : {1e-7, 1e-6, 5e-6}) {
    const double h = 1e-4 * d;
    const double dE =
        (HertzTsuji::energy(p, d + h, 1e-3) - HertzTsuji::energy(p, d - h, 1e-3)) / (2 * h);
    EXPECT_NEAR(HertzTsuji::force(p, d, 1e-3, 1e-5).elastic, dE, 1e-6 * dE);
    PairMaterial lin = p;
    lin.k_linear = 1e4;
    const double dL =
        (LinearSpringDashpot::energy(lin, d + h, 0) - LinearSpringDashpot::energy(lin, d - h, 0)) /
        (2 * h);
    EXPECT_NEAR(LinearSpringDashpot::force(lin, d, 0, 1e-5).elastic, dL, 1e-6 * dL);
  }
}

TEST(ContactLaw, ClippedNormalForceIsNeverAttractive) {
  PairMaterial p = steel_like(0.0);
  p.alpha_n = 2.0;
  p.finalize();
  Vec3 xi = Vec3::Zero();
  // Fast separation at small overlap: the dashpot would pull.
  const auto r = evaluate_contact<HertzTsuji, NoTangential, NoRolling>(
      p, geometry(Vec3::UnitZ(), 1e-9, Vec3(0, 0, 1.0)), xi, 1e-6);
  EXPECT_EQ(r.fn, 0.0);
  p.clip_attractive = false;
  const auto u = evaluate_contact<HertzTsuji, NoTangential, NoRolling>(
      p, geometry(Vec3::UnitZ(), 1e-9, Vec3(0, 0, 1.0)), xi, 1e-6);
  EXPECT_LT(u.fn, 0.0);
}

// The branch-free lane form used by the batched pair loop against evaluate_contact(): random
// pairs that stick, slide, separate fast enough to clip, with and without history, for every
// combination of pieces the dispatch table offers.
namespace {
template <class N, class T, class R>
double lane_form_deviation(bool clip, int& sliding, int& clipped) {
  std::uint64_t s = 88172645463325252ull;
  auto uni = [&](double lo, double hi) {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return lo + (hi - lo) * static_cast<double>(s >> 11) / 9007199254740992.0;
  };
  double worst = 0.0;
  for (int c = 0; c < 4000; ++c) {
    PairMaterial p;
    p.e_star = uni(1e6, 1e10);
    p.g_star = uni(0.3, 0.45) * p.e_star;
    p.friction = uni(0.0, 0.8);
    p.rolling_friction = uni(0.0, 0.1);
    p.alpha_n = uni(0.0, 1.5);
    p.beta_t = uni(0.0, 1.0);
    p.k_linear = uni(1e3, 1e6);
    p.kt_ratio = 2.0 / 7.0;
    p.clip_attractive = clip;
    p.finalize();
    const double ri = uni(1e-3, 3e-3), rj = uni(1e-3, 3e-3);
    const double mi = uni(1e-5, 1e-3), mj = uni(1e-5, 1e-3);
    const Vec3 n = Vec3(uni(-1, 1), uni(-1, 1), uni(-1, 1)).normalized();
    const double dist = (ri + rj) * (1.0 - uni(1e-6, 2e-2));
    const Vec3 d = dist * n;
    const Vec3 vi(uni(-2, 2), uni(-2, 2), uni(-2, 2)), vj(uni(-2, 2), uni(-2, 2), uni(-2, 2));
    const Vec3 oi(uni(-500, 500), uni(-500, 500), uni(-500, 500));
    const Vec3 oj(uni(-500, 500), uni(-500, 500), uni(-500, 500));
    Vec3 xi =
        c % 3 == 0 ? Vec3::Zero() : Vec3(uni(-1e-5, 1e-5), uni(-1e-5, 1e-5), uni(-1e-5, 1e-5));
    Vec3 xl = xi;
    const double dt = 1e-6;
    // The reference, fed as the pair loop fed it before.
    const double d2 = d.squaredNorm();
    const double inv = 1.0 / std::sqrt(d2);
    ContactGeometry g;
    g.n = d * inv;
    g.overlap = ri + rj - d2 * inv;
    g.v_rel = (vi - vj) - (ri * oi + rj * oj).cross(g.n);
    g.omega_rel = oi - oj;
    g.r_eff = ri * rj / (ri + rj);
    g.m_eff = mi * mj / (mi + mj);
    const ContactResult ref = evaluate_contact<N, T, R>(p, g, xi, dt);
    const Vec3 w = ri * oi + rj * oj;
    const LaneContact l = evaluate_contact_lane<N, T, R>(
        p, d.x(), d.y(), d.z(), d2, ri, rj, mi, mj, vi.x() - vj.x(), vi.y() - vj.y(),
        vi.z() - vj.z(), w.x(), w.y(), w.z(), g.omega_rel.x(), g.omega_rel.y(), g.omega_rel.z(),
        xl.x(), xl.y(), xl.z(), dt);
    const Vec3 ft = ref.force - ref.fn * g.n;
    const double fscale = ref.force.norm() + 1e-300;
    worst = std::max(worst, (Vec3(l.fx, l.fy, l.fz) - ref.force).norm() / fscale);
    if (T::active) {
      worst = std::max(worst, (Vec3(l.cx, l.cy, l.cz) - ft.cross(g.n)).norm() / fscale);
      worst = std::max(worst, (xl - xi).norm() / (xi.norm() + 1e-300));
      sliding += ft.norm() >= p.friction * ref.fn * (1.0 - 1e-12) && ref.fn > 0.0;
    }
    if (R::active)
      worst = std::max(worst, (Vec3(l.mx, l.my, l.mz) - ref.rolling_torque).norm() /
                                  (ref.rolling_torque.norm() + 1e-300));
    clipped += ref.fn == 0.0;
  }
  return worst;
}
}  // namespace

TEST(ContactLaw, LaneFormEqualsTheReferenceForEveryCombination) {
  double worst = 0.0;
  int sliding = 0, clipped = 0;
  for (bool clip : {true, false}) {
    worst = std::max(worst,
                     lane_form_deviation<HertzTsuji, Mindlin, NoRolling>(clip, sliding, clipped));
    worst = std::max(worst, lane_form_deviation<HertzTsuji, Mindlin, RollingConstantTorque>(
                                clip, sliding, clipped));
    worst = std::max(worst, lane_form_deviation<HertzTsuji, LinearTangential, NoRolling>(
                                clip, sliding, clipped));
    worst = std::max(worst, lane_form_deviation<HertzTsuji, NoTangential, RollingConstantTorque>(
                                clip, sliding, clipped));
    worst = std::max(worst, lane_form_deviation<LinearSpringDashpot, Mindlin, NoRolling>(
                                clip, sliding, clipped));
    worst = std::max(
        worst, lane_form_deviation<LinearSpringDashpot, LinearTangential, RollingConstantTorque>(
                   clip, sliding, clipped));
    worst = std::max(worst, lane_form_deviation<LinearSpringDashpot, NoTangential, NoRolling>(
                                clip, sliding, clipped));
  }
  std::printf(
      "[lane form] 56000 contacts (%d sliding, %d clipped): largest relative deviation %.2e\n",
      sliding, clipped, worst);
  EXPECT_GT(sliding, 1000);
  EXPECT_GT(clipped, 100);
  EXPECT_LT(worst, 1e-12);
}
