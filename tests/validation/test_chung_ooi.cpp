// Chung & Ooi (2011) benchmark tests 1-4 against the analytic Hertz values
// (../shared/reference/hertz_impact_analytic.csv) and the digitised reference curves
// (chung_ooi_2011_digitised.csv). Each test prints the error it measured.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/dem_driver.hpp"
#include "support/reference.hpp"
#include "wetsep/validation/impact.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

constexpr double kRigid = 1e40;  // Young's modulus of a rigid wall

struct Impact {
  double max_overlap = 0.0, max_force = 0.0, contact_time = 0.0;
  Vec3 v_out = Vec3::Zero(), omega_out = Vec3::Zero();
  std::vector<std::pair<double, double>> loading;  // (overlap, force) while loading
};

// Run until the contact has ended (and the bodies separate); `overlap` gives the current overlap.
template <class Overlap>
Impact run_impact(SolidSystem& sys, double dt, Overlap overlap, int max_steps = 2000000) {
  Impact out;
  sys.compute_forces(dt);
  bool touched = false, loading = true;
  double t = 0.0;
  for (int s = 0; s < max_steps; ++s) {
    sys.step(dt, t += dt);
    const double d = overlap();
    const double f = sys.particles().force[0].norm();
    if (sys.particles().contacts[0] > 0) {
      touched = true;
      out.contact_time += dt;
      if (d > out.max_overlap) {
        out.max_overlap = d;
      } else {
        loading = false;
      }
      out.max_force = std::max(out.max_force, f);
      if (loading) out.loading.emplace_back(d, f);
    } else if (touched) {
      break;
    }
  }
  out.v_out = sys.particles().v[0];
  out.omega_out = sys.particles().omega[0];
  return out;
}

double rel(double a, double b) {
  return std::abs(a - b) / std::abs(b);
}

// Sphere (radius R, density rho, material 0) falling at speed v along -n onto the plane z = 0
// (material 1), optionally with a tangential velocity along +x.
Impact wall_impact(const Material& sphere, const Material& wall, double R, double rho, double vn,
                   double vt, double dt, const std::string& tangential = "none") {
  DemSetup s;
  s.model.tangential = tangential;
  s.materials = {sphere, wall};
  s.domain = {Vec3(-2, -2, -2), Vec3(2, 2, 2)};
  auto sys = make_system(s);
  add_wall(*sys, plate(std::max(1.0, 20 * R), 0.0, 2), 1);
  sys->set_max_diameter(2 * R);
  sys->particles().add(0, 0, 0, R, rho, Vec3(0, 0, R * (1 + 1e-6)), Vec3(vt, 0, -vn));
  sys->sync_sizes();
  return run_impact(*sys, dt, [&] { return R - sys->particles().x[0].z(); });
}

}  // namespace

TEST(ChungOoi, Test1TwoSpheresElasticNormalImpact) {
  const Table hz = read_table("hertz_impact_analytic.csv");
  for (const std::string name : {"T1_glass", "T1_limestone"}) {
    const std::size_t row = hz.find("case", name);
    const double R = hz.num(row, "R_m"), rho = hz.num(row, "rho_kg_m3");
    const double E = hz.num(row, "E_Pa"), nu = hz.num(row, "nu"), v = hz.num(row, "v_rel_m_s");
    const double tc = hz.num(row, "t_contact_s");
    DemSetup s;
    s.model.tangential = "none";
    s.materials = {material("m", E, nu, 1.0)};
    auto sys = make_system(s);
    sys->set_max_diameter(2 * R);
    sys->particles().add(0, 0, 0, R, rho, Vec3(-R * (1 + 1e-7), 0, 0), Vec3(0.5 * v, 0, 0));
    sys->particles().add(1, 0, 0, R, rho, Vec3(R * (1 + 1e-7), 0, 0), Vec3(-0.5 * v, 0, 0));
    sys->sync_sizes();
    const double dt = tc / 1000.0;
    auto& p = sys->particles();
    const Impact im = run_impact(*sys, dt, [&] { return 2 * R - (p.x[1] - p.x[0]).norm(); });
    const double e_d = rel(im.max_overlap, hz.num(row, "delta_max_m"));
    const double e_f = rel(im.max_force, hz.num(row, "F_max_N"));
    const double e_t = rel(im.contact_time, tc);
    const double e_v = rel(std::abs(im.v_out.x()), 0.5 * v);
    std::printf(
        "[chung-ooi 1 %s] delta_max err %.3e, F_max err %.3e, t_c err %.3e, rebound err %.3e\n",
        name.c_str(), e_d, e_f, e_t, e_v);
    EXPECT_LT(e_d, 0.01);
    EXPECT_LT(e_f, 0.01);
    EXPECT_LT(e_t, 0.01);
    EXPECT_LT(e_v, 1e-3);
    EXPECT_NEAR(p.v[0].x() + p.v[1].x(), 0.0, 1e-9 * v);  // momentum conserved
    if (name == "T1_glass") {
      // Loading curve against the digitised reference (digitisation error ~1-2 %).
      const Table dig = read_table("chung_ooi_2011_digitised.csv");
      double worst = 0.0;
      for (std::size_t r = 0; r < dig.rows.size(); ++r) {
        if (dig.rows[r][0] != "test1_F_vs_delta") continue;
        const double d = dig.num(r, "x") * 1e-6, f = dig.num(r, "y") * 1e3;
        if (f < 1000.0) continue;
        for (std::size_t k = 1; k < im.loading.size(); ++k)
          if (im.loading[k].first >= d) {
            const auto& a = im.loading[k - 1];
            const auto& b = im.loading[k];
            const double fi =
                a.second + (b.second - a.second) * (d - a.first) / (b.first - a.first);
            worst = std::max(worst, rel(fi, f));
            break;
          }
      }
      std::printf("[chung-ooi 1 glass] F(delta) vs digitised curve: max err %.3e\n", worst);
      EXPECT_LT(worst, 0.05);
    }
  }
}

TEST(ChungOoi, Test2SphereRigidPlaneElasticNormalImpact) {
  for (const std::string name : {"T2_Al_alloy", "T2_Mg_alloy"}) {
    const auto hz = validation::read_hertz_case(reference_path("hertz_impact_analytic.csv"), name);
    const auto im = validation::sphere_plane_impact(hz, hz.contact_time / 1000.0);
    std::printf(
        "[chung-ooi 2 %s] delta_max err %.3e, F_max err %.3e, t_c err %.3e, rebound err %.3e\n",
        name.c_str(), im.overlap_error, im.force_error, im.time_error, im.rebound_error);
    EXPECT_LT(im.overlap_error, 0.01);
    EXPECT_LT(im.force_error, 0.01);
    EXPECT_LT(im.time_error, 0.01);
    EXPECT_LT(im.rebound_error, 1e-3);
  }
}

// The project's 4 mm sphere (E = 1e7 Pa) on a rigid plane at the DEM's time steps, from the
// accepted limit (half the Rayleigh time) down: the largest of the overlap, force, contact-time
// and rebound errors shrinks with the step at second order (velocity Verlet), and at the limit
// it stays within what a float-sink run can live with.
TEST(ChungOoi, ImpactErrorShrinksWithTheTimeStep) {
  const auto hz = validation::read_hertz_case(reference_path("hertz_impact_analytic.csv"),
                                              "proj_d4mm_E1e+07_wall");
  std::vector<double> err;
  const std::vector<double> fractions = {0.5, 0.2, 0.1, 0.05, 0.02};
  for (double f : fractions) {
    const auto im = validation::sphere_plane_impact(hz, f * hz.rayleigh_time);
    err.push_back(std::max({im.overlap_error, im.force_error, im.time_error, im.rebound_error}));
    std::printf(
        "[impact 4 mm] dt = %.2f t_R (%lld steps): overlap err %.3e, force err %.3e, t_c err "
        "%.3e, rebound err %.3e\n",
        f, im.steps, im.overlap_error, im.force_error, im.time_error, im.rebound_error);
  }
  for (std::size_t i = 1; i < err.size(); ++i)
    EXPECT_LT(err[i], err[i - 1]) << "dt = " << fractions[i] << " t_R";
  const double order = std::log(err[2] / err[3]) / std::log(2.0);
  std::printf("[impact 4 mm] observed order between 0.1 and 0.05 t_R: %.2f\n", order);
  EXPECT_GT(order, 1.5);
  EXPECT_LT(err.front(), 0.03);  // at the step limit
  EXPECT_LT(err.back(), 1e-4);
}

TEST(ChungOoi, Test3NormalImpactWithDampingReproducesRestitution) {
  const Table hz = read_table("hertz_impact_analytic.csv");
  for (const std::string name : {"T3_Al_oxide", "T3_cast_iron"}) {
    const std::size_t row = hz.find("case", name);
    const double R = hz.num(row, "R_m"), rho = hz.num(row, "rho_kg_m3");
    const double E = hz.num(row, "E_Pa"), nu = hz.num(row, "nu"), v = hz.num(row, "v_rel_m_s");
    const double tc = hz.num(row, "t_contact_s");
    double worst = 0.0;
    for (double e : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0}) {
      const Impact im = wall_impact(material("s", E, nu, e), material("wall", kRigid, 0.3, e), R,
                                    rho, v, 0.0, tc / 500.0);
      const double out = im.v_out.z() / v;
      worst = std::max(worst, std::abs(out - e) / e);
      EXPECT_NEAR(out, e, 0.01 * e) << name << " e = " << e;
    }
    std::printf("[chung-ooi 3 %s] restitution e = 0.1..1.0: max relative error %.3e\n",
                name.c_str(), worst);
  }
}

TEST(ChungOoi, Test4ObliqueImpactTangentialRestitutionAndSpin) {
  // Al oxide sphere on a rigid plane, |v| = 3.9 m/s, e = 0.98, mu = 0.092.
  const double R = 0.0025, rho = 4000.0, E = 3.8e11, nu = 0.23, speed = 3.9, e = 0.98, mu = 0.092;
  const Table hz = read_table("hertz_impact_analytic.csv");
  const double tc = hz.num(hz.find("case", "T3_Al_oxide"), "t_contact_s");
  const Table dig = read_table("chung_ooi_2011_digitised.csv");
  auto digitised = [&](const std::string& series, double angle) {
    double best = 1e9, val = 0.0;
    for (std::size_t r = 0; r < dig.rows.size(); ++r)
      if (dig.rows[r][0] == series && std::abs(dig.num(r, "x") - angle) < best) {
        best = std::abs(dig.num(r, "x") - angle);
        val = dig.num(r, "y");
      }
    return val;
  };
  // Sliding throughout the contact for tan(theta) > (7/2) mu (1 + e): theta > 32.5 deg.
  const double theta_slide = std::atan(3.5 * mu * (1 + e)) * 180.0 / kPi;
  double worst_analytic = 0.0, worst_digitised_et = 0.0, worst_digitised_w = 0.0;
  for (double deg : {5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0}) {
    const double th = deg * kPi / 180.0;
    const double vn = speed * std::cos(th), vt = speed * std::sin(th);
    const Impact im = wall_impact(material("s", E, nu, e, mu), material("wall", kRigid, 0.3, e, mu),
                                  R, rho, vn, vt, tc / 500.0, "mindlin");
    const double et = im.v_out.x() / vt;
    const double w = im.omega_out.y();  // spin about +y for motion along +x on a floor
    if (deg > theta_slide + 2.0) {
      const double et_a = 1.0 - mu * (1 + e) / std::tan(th);
      const double w_a = 2.5 * mu * (1 + e) * vn / R;
      worst_analytic = std::max({worst_analytic, rel(et, et_a), rel(std::abs(w), w_a)});
      EXPECT_NEAR(et, et_a, 0.01 * et_a) << deg << " deg";
      EXPECT_NEAR(std::abs(w), w_a, 0.015 * w_a) << deg << " deg";
    }
    // Against the digitised DEM reference curves (Kratos uses 10 %; we allow 10 % + 0.02).
    const double et_d = digitised("test4_et", deg), w_d = digitised("test4_omega", deg);
    worst_digitised_et = std::max(worst_digitised_et, std::abs(et - et_d));
    worst_digitised_w =
        std::max(worst_digitised_w, std::abs(std::abs(w) - std::abs(w_d)) / std::abs(w_d));
    EXPECT_NEAR(et, et_d, 0.1 * et_d + 0.02) << deg << " deg";
    if (deg >= 10.0) {
      EXPECT_NEAR(std::abs(w), std::abs(w_d), 0.1 * std::abs(w_d) + 10.0) << deg;
    }
    EXPECT_GT(w, 0.0) << "the sphere must roll forward";
  }
  std::printf(
      "[chung-ooi 4] sliding regime (> %.1f deg) vs analytic: max rel err %.3e; vs digitised: "
      "e_t max abs err %.3e, omega max rel err %.3e\n",
      theta_slide, worst_analytic, worst_digitised_et, worst_digitised_w);
}

TEST(ChungOoi, LinearSpringDashpotReproducesRestitutionAndContactTime) {
  // The alternative normal law: a linear spring k with damping calibrated to e. Analytic
  // elastic contact time pi sqrt(m*/k) (sphere on a rigid plane: m* = m).
  const double R = 0.0025, rho = 4000.0, v = 1.0, k = 1e5;
  const double m = rho * 4.0 / 3.0 * kPi * R * R * R;
  const double tc = kPi * std::sqrt(m / k);
  double worst = 0.0;
  for (double e : {0.2, 0.5, 0.8, 1.0}) {
    DemSetup s;
    s.model.normal = "linear";
    s.model.tangential = "none";
    s.model.linear_stiffness = k;
    s.materials = {material("s", 1e9, 0.3, e), material("wall", kRigid, 0.3, e)};
    s.domain = {Vec3(-1, -1, -1), Vec3(1, 1, 1)};
    auto sys = make_system(s);
    add_wall(*sys, plate(0.5, 0.0, 2), 1);
    sys->set_max_diameter(2 * R);
    sys->particles().add(0, 0, 0, R, rho, Vec3(0, 0, R * (1 + 1e-9)), Vec3(0, 0, -v));
    sys->sync_sizes();
    const Impact im = run_impact(*sys, tc / 2000.0, [&] { return R - sys->particles().x[0].z(); });
    const double out = im.v_out.z() / v;
    worst = std::max(worst, std::abs(out - e) / e);
    EXPECT_NEAR(out, e, 0.01 * e) << "e = " << e;
    if (e == 1.0) {
      EXPECT_NEAR(im.contact_time, tc, 0.01 * tc);
      EXPECT_NEAR(im.max_overlap, v * std::sqrt(m / k), 0.01 * v * std::sqrt(m / k));
    }
  }
  std::printf("[linear law] restitution e = 0.2..1.0: max relative error %.3e\n", worst);
}
