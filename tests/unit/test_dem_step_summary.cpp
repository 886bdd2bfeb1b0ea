// The DEM step's summary of the particles (gathered in its last pass, read by the stability
// monitor and the removal test instead of two more passes) says what a pass of its own would:
// the same count of particles above the speed limit or not finite, the same bounding box, and
// nothing where the step could not gather it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "support/dem_driver.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

struct Spheres {
  std::unique_ptr<SolidSystem> sys;
  double dt = 0.0;
};

// 300 spheres (above the size from which the step runs its loops in parallel) in a loose
// lattice with random velocities of up to ~2 m/s, under gravity, in a closed box.
Spheres make_spheres(int threads = 1) {
  const double r = 0.002, rho = 1000.0, E = 1e7, nu = 0.3;
  DemSetup s;
  s.materials = {material("p", E, nu, 0.5, 0.5), material("w", E, nu, 0.5, 0.5)};
  s.gravity = Vec3(0.0, 0.0, -9.81);
  s.domain = {Vec3::Constant(-0.001), Vec3::Constant(0.061)};
  Spheres sc;
  sc.sys = make_system(s);
  sc.sys->set_threads(threads);
  add_wall(*sc.sys, box_mesh(Vec3::Zero(), Vec3::Constant(0.06)), 1);
  sc.sys->set_max_diameter(2 * r);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int id = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 3; ++k)
        sc.sys->particles().add(id++, 0, 0, r, rho,
                                Vec3(0.004 + 0.0058 * i, 0.004 + 0.0058 * j, 0.004 + 0.0045 * k),
                                1.2 * Vec3(u(rng), u(rng), u(rng)));
  sc.sys->sync_sizes();
  sc.dt = 0.1 * rayleigh_time(r, rho, E, nu);
  sc.sys->compute_forces(sc.dt);
  return sc;
}

// What a pass of its own finds: the monitor's test, and the bounding box.
struct Pass {
  int n_bad = 0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
};
Pass own_pass(const SolidParticles& p, double limit) {
  Pass out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double t = p.x[i].sum() + p.v[i].sum() + p.omega[i].sum();
    out.n_bad += !(p.v[i].norm() <= limit) || !std::isfinite(t);
    out.lo = out.lo.cwiseMin(p.x[i]);
    out.hi = out.hi.cwiseMax(p.x[i]);
  }
  return out;
}

}  // namespace

TEST(DemStepSummary, CountsAndBoundsAsAPassOfItsOwn) {
  Spheres sc = make_spheres();
  SolidSystem& sys = *sc.sys;
  EXPECT_FALSE(sys.take_step_summary().valid) << "no step yet";
  const double limit = 1.0;  // m/s: some of the spheres are faster
  sys.set_speed_limit(limit);
  double t = 0.0;
  int checked = 0, worst_mismatch = 0, most_bad = 0;
  for (int k = 0; k < 2000; ++k) {
    sys.step(sc.dt, t += sc.dt);
    if (k % 50 != 49) continue;
    const SolidSystem::StepSummary s = sys.take_step_summary();
    ASSERT_TRUE(s.valid) << "step " << k;
    const Pass own = own_pass(sys.particles(), limit);
    EXPECT_EQ(s.n, sys.particles().size());
    EXPECT_EQ(s.n_bad, own.n_bad) << "step " << k;
    EXPECT_EQ(s.lo, own.lo) << "step " << k;
    EXPECT_EQ(s.hi, own.hi) << "step " << k;
    worst_mismatch = std::max(worst_mismatch, std::abs(s.n_bad - own.n_bad));
    most_bad = std::max(most_bad, own.n_bad);
    EXPECT_FALSE(sys.take_step_summary().valid) << "handed over once";
    ++checked;
  }
  std::printf(
      "[step summary] %d steps compared, up to %d of %zu spheres above %.1f m/s, "
      "largest count difference %d\n",
      checked, most_bad, sys.particles().size(), limit, worst_mismatch);
  EXPECT_GT(most_bad, 0) << "the test must have particles above the limit";
}

TEST(DemStepSummary, ANonFiniteVelocityIsCounted) {
  Spheres sc = make_spheres();
  SolidSystem& sys = *sc.sys;
  sys.set_speed_limit(1e3);
  sys.step(sc.dt, sc.dt);
  EXPECT_EQ(sys.take_step_summary().n_bad, 0);
  sys.particles().omega[17].z() = std::numeric_limits<double>::quiet_NaN();
  sys.step(sc.dt, 2 * sc.dt);
  const SolidSystem::StepSummary s = sys.take_step_summary();
  ASSERT_TRUE(s.valid);
  EXPECT_GE(s.n_bad, 1);
}

TEST(DemStepSummary, NoneWhereTheStepCannotGatherIt) {
  Spheres sc = make_spheres();
  SolidSystem& sys = *sc.sys;
  sys.step(sc.dt, sc.dt);
  sys.compute_forces(sc.dt);  // forces without a kick
  EXPECT_FALSE(sys.take_step_summary().valid);
  // A rigid class is projected after the pass: its velocities are not the ones counted.
  sys.set_rigid_classes({1});
  sys.step(sc.dt, 2 * sc.dt);
  EXPECT_FALSE(sys.take_step_summary().valid);
}

// A run of steps (SolidSystem::steps(), one parallel region for many steps) is the same as as
// many step() calls, bit for bit, on one thread and on two, and it stops after the very step
// after which the driver has to act: a particle leaves the domain, meets a removal zone, or is
// too fast.
namespace {

void expect_same_state(const SolidParticles& a, const SolidParticles& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(a.x[i][c], b.x[i][c]) << what << ": particle " << i;
      ASSERT_EQ(a.v[i][c], b.v[i][c]) << what << ": particle " << i;
      ASSERT_EQ(a.omega[i][c], b.omega[i][c]) << what << ": particle " << i;
    }
}

Box wide_box() {
  return {Vec3::Constant(-1.0), Vec3::Constant(1.0)};
}

// The first step k (1-based, stepping one by one from t = 0) after which `halts` holds of the
// summary, or 0 if none within max_steps.
template <class Halts>
int first_step_where(Spheres& sc, int max_steps, Halts&& halts) {
  for (int k = 1; k <= max_steps; ++k) {
    sc.sys->step(sc.dt, k * sc.dt);
    if (halts(sc.sys->take_step_summary())) return k;
  }
  return 0;
}

}  // namespace

TEST(DemSteps, ARunOfStepsIsStepByStepBitForBit) {
  for (int threads : {1, 2}) {
    Spheres a = make_spheres(threads), b = make_spheres(threads);
    for (int k = 1; k <= 600; ++k) a.sys->step(a.dt, k * a.dt);
    const SolidSystem::BatchStop stop{wide_box(), {}};
    int done = 0;
    for (int count : {250, 250, 100}) {
      const int k = b.sys->steps(b.dt, done, count, stop);
      EXPECT_EQ(k, count) << "nothing asks it to stop";
      done += k;
    }
    ASSERT_EQ(done, 600);
    expect_same_state(a.sys->particles(), b.sys->particles(),
                      threads == 1 ? "one thread" : "two threads");
    std::printf(
        "[steps] %d thread(s): 600 steps in runs of 250, 250 and 100 equal step() bit "
        "for bit\n",
        threads);
  }
}

// On two threads a run of steps goes by shards (SolidSystem::steps_by_shards()): each thread
// steps the particles it owns, with copies of their neighbours that the other owns, in memory of
// its own. Through neighbour builds inside the run (after which the shards are made again), it
// ends where one thread does, bit for bit: positions, velocities, spins, forces, contact counts
// and the pairs' history handed back.
TEST(DemSteps, ARunOfStepsByShardsEndsWhereOneThreadDoes) {
  const SolidSystem::BatchStop stop{wide_box(), {}};
  Spheres one = make_spheres(1), two = make_spheres(2);
  ASSERT_EQ(one.sys->steps(one.dt, 0, 3000, stop), 3000);
  EXPECT_TRUE(one.sys->shard_sizes().empty()) << "one thread needs no shards";
  const long long builds_before = two.sys->timings().neighbor_builds;
  ASSERT_EQ(two.sys->steps(two.dt, 0, 3000, stop), 3000);
  const long long builds = two.sys->timings().neighbor_builds - builds_before;
  EXPECT_GE(builds, 2) << "the run must make its shards again after a build";
  const auto shards = two.sys->shard_sizes();
  ASSERT_EQ(shards.size(), 2u);
  const int n = static_cast<int>(two.sys->particles().size());
  EXPECT_EQ(shards[0].owned + shards[1].owned, n) << "every particle has one owner";
  for (const auto& sh : shards) {  // a slab's boundary, not the other thread's whole range
    EXPECT_GT(sh.ghosts, 0);
    EXPECT_LT(sh.ghosts, sh.owned / 2);
  }
  const SolidParticles &a = one.sys->particles(), &b = two.sys->particles();
  expect_same_state(a, b, "by shards");
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(a.force[i][c], b.force[i][c]) << "particle " << i;
      ASSERT_EQ(a.torque[i][c], b.torque[i][c]) << "particle " << i;
    }
    ASSERT_EQ(a.contacts[i], b.contacts[i]) << "particle " << i;
  }
  const auto ha = one.sys->pair_history(), hb = two.sys->pair_history();
  ASSERT_EQ(ha.size(), hb.size());
  ASSERT_GT(ha.size(), 0u) << "the spheres must have settled into contacts";
  for (std::size_t k = 0; k < ha.size(); ++k) {
    ASSERT_EQ(ha[k].id_i, hb[k].id_i);
    ASSERT_EQ(ha[k].id_j, hb[k].id_j);
    for (int c = 0; c < 3; ++c) ASSERT_EQ(ha[k].xi[c], hb[k].xi[c]);
  }
  std::printf(
      "[shards] 3000 steps by 2 shards (%d + %d owned, %d + %d ghosts, %lld builds) end where "
      "one thread does, bit for bit (%zu pairs' history)\n",
      shards[0].owned, shards[1].owned, shards[0].ghosts, shards[1].ghosts, builds, ha.size());
}

TEST(DemSteps, StopsAfterTheStepAfterWhichTheDriverMustAct) {
  // The spheres' bounding box at the start, a little larger.
  Spheres probe = make_spheres();
  const Pass start = own_pass(probe.sys->particles(), 1e9);
  const Vec3 margin = Vec3::Constant(0.0005);
  struct Case {
    const char* name;
    SolidSystem::BatchStop stop;
    double limit;  // m/s; 0: one sphere pushed past the fastest start speed
  };
  const std::vector<Case> cases = {
      {"a sphere leaves the domain", {{start.lo - margin, start.hi + margin}, {}}, 1e9},
      {"a sphere meets a removal zone",
       {wide_box(), {{Vec3(start.hi.x() + 0.0003, -1.0, -1.0), Vec3::Constant(1.0)}}},
       1e9},
      {"a sphere is too fast", {wide_box(), {}}, 0.0},  // (limit: see below)
  };
  // One sphere is pushed upwards (500 m/s^2) until it is faster than all were at the start.
  const int pushed = 17;
  double v_start = 0.0;
  for (const Vec3& v : probe.sys->particles().v) v_start = std::max(v_start, v.norm());
  for (const Case& c : cases) {
    Spheres a = make_spheres(2), b = make_spheres(2);
    const bool push = c.limit == 0.0;
    for (Spheres* sc : {&a, &b}) {
      sc->sys->set_speed_limit(push ? v_start + 0.2 : c.limit);
      if (push) {
        SolidParticles& p = sc->sys->particles();
        p.f_ext[pushed] = p.mass[pushed] * Vec3(0.0, 0.0, 500.0);
      }
    }
    const Box& keep = c.stop.keep;
    const int expected = first_step_where(a, 3000, [&](const SolidSystem::StepSummary& s) {
      bool halt = s.n_bad > 0 || !(keep.contains(s.lo) && keep.contains(s.hi));
      for (const Box& z : c.stop.zones)
        halt = halt ||
               ((s.lo.array() <= z.max.array()).all() && (s.hi.array() >= z.min.array()).all());
      return halt;
    });
    ASSERT_GT(expected, 10) << c.name << ": the case must stop within the run, not at once";
    const int done = b.sys->steps(b.dt, 0, 3000, c.stop);
    EXPECT_EQ(done, expected) << c.name;
    expect_same_state(a.sys->particles(), b.sys->particles(), c.name);
    const SolidSystem::StepSummary s = b.sys->take_step_summary();
    EXPECT_TRUE(s.valid) << c.name << ": the summary is the last step's";
    std::printf("[steps] %s: the run of 3000 stopped after step %d, as step by step\n", c.name,
                done);
  }
}

// Every array of the particles that a step goes through keeps room after its end (see
// SolidSystem::kArrayRoomBytes), also after the renumbering by cell, a removal and an insertion
// made the arrays anew, from the next step on; and the arrays moved to make room change no
// result: two threads end where the same steps on one thread do, bit for bit.
TEST(DemSteps, TheParticleArraysKeepRoomAfterTheirEnds) {
  Spheres sc = make_spheres(2);
  SolidSystem& sys = *sc.sys;
  const SolidParticles& p = sys.particles();
  auto expect_room = [&](const char* when) {
    auto room = [](const auto& v) { return (v.capacity() - v.size()) * sizeof(v[0]); };
    const std::pair<const char*, std::size_t> rooms[] = {{"x", room(p.x)},
                                                         {"v", room(p.v)},
                                                         {"omega", room(p.omega)},
                                                         {"force", room(p.force)},
                                                         {"torque", room(p.torque)},
                                                         {"f_ext", room(p.f_ext)},
                                                         {"radius", room(p.radius)},
                                                         {"mass", room(p.mass)},
                                                         {"inv_mass", room(p.inv_mass)},
                                                         {"inv_inertia", room(p.inv_inertia)},
                                                         {"contacts", room(p.contacts)},
                                                         {"material", room(p.material)}};
    std::size_t least = rooms[0].second;
    for (const auto& [name, bytes] : rooms) {
      EXPECT_GE(bytes, SolidSystem::kArrayRoomBytes) << when << ": " << name;
      least = std::min(least, bytes);
    }
    std::printf("[layout] %s: at least %zu bytes of room after each of the %zu arrays\n", when,
                least, std::size(rooms));
  };
  double t = 0.0;
  for (int k = 0; k < 200; ++k) sys.step(sc.dt, t += sc.dt);
  expect_room("after 200 steps");
  sys.sort_by_cell();  // (the arrays made anew, in the new order)
  sys.step(sc.dt, t += sc.dt);
  expect_room("after the renumbering by cell and a step");
  std::vector<char> gone(p.size(), 0);
  for (std::size_t i = 0; i < gone.size(); i += 3) gone[i] = 1;
  sys.remove(gone);
  sys.step(sc.dt, t += sc.dt);
  expect_room("after removing a third and a step");
  sys.particles().add(9999, 0, 0, 0.002, 1000.0, Vec3(0.03, 0.03, 0.05), Vec3::Zero());
  sys.sync_sizes();
  sys.invalidate_neighbors();
  sys.step(sc.dt, t += sc.dt);
  expect_room("after an insertion and a step");
  // The same steps on one thread give the same state, bit for bit.
  Spheres one = make_spheres(1);
  double t1 = 0.0;
  for (int k = 0; k < 200; ++k) one.sys->step(one.dt, t1 += one.dt);
  one.sys->sort_by_cell();
  one.sys->step(one.dt, t1 += one.dt);
  one.sys->remove(gone);
  one.sys->step(one.dt, t1 += one.dt);
  one.sys->particles().add(9999, 0, 0, 0.002, 1000.0, Vec3(0.03, 0.03, 0.05), Vec3::Zero());
  one.sys->sync_sizes();
  one.sys->invalidate_neighbors();
  one.sys->step(one.dt, t1 += one.dt);
  expect_same_state(one.sys->particles(), p, "one thread against two");
}
