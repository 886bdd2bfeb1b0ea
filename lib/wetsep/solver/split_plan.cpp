// How a run would be split over ranks: the costs of the particle types measured over the first
// steps, and the recursive bisection of the domain they weight (decomposition/bisection.hpp).
#include <algorithm>
#include <array>

#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/decomposition/bisection.hpp"
#include "wetsep/decomposition/parts_info.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep {

SplitPlan Simulation::plan_split(int ranks, int measure_steps) {
  if (ranks < 1) throw Error("the number of ranks must be at least 1");
  SplitPlan plan;
  plan.ranks = ranks;
  plan.domain = domain_;
  // The particles where they are now, by type.
  std::vector<Vec3> x;
  std::vector<int> type;  // 0 fluid, 1 wall, 2 solid
  auto take = [&](const std::vector<Vec3>& from, int t) {
    x.insert(x.end(), from.begin(), from.end());
    type.insert(type.end(), from.size(), t);
  };
  if (fluid_) {
    take(fluid_->particles().x, 0);
    take(fluid_->wall_particles().x, 1);
  }
  if (solids_) take(solids_->particles().x, 2);
  const std::size_t counts[3] = {fluid_ ? fluid_->particles().size() : 0,
                                 fluid_ ? fluid_->wall_particles().size() : 0,
                                 solids_ ? solids_->particles().size() : 0};
  // The halo counted: within one interaction range of every phase of a shared border.
  if (fluid_) plan.cell = std::max(plan.cell, fluid_->support_radius());
  if (coupling_) plan.cell = std::max(plan.cell, coupling_->support_radius());
  if (solids_) plan.cell = std::max(plan.cell, solids_->interaction_range());
  if (!(plan.cell > 0.0)) throw Error("the case has no particles to split");
  // The boxes the run starts with, from the particles as they are now (before the steps below).
  plan.first_boxes = first_boxes(ranks, &plan.first_cell);
  // The costs per particle and step, from the phases' times over the steps taken here: the
  // fluid's passes but the wall particles' to the fluid particles, that one to the wall
  // particles, the DEM (its sub-steps included) and the coupling to the solids.
  collect_timings();
  const RunTimings before = timings_;
  const long long step0 = step_;
  const long long want = std::max(1, measure_steps);
  while (step_ - step0 < want && time_ < scene_.run.end_time) advance_up_to(want - (step_ - step0));
  collect_timings();
  plan.measured_steps = static_cast<int>(step_ - step0);
  const double steps = static_cast<double>(std::max<long long>(1, step_ - step0));
  const RunTimings& t = timings_;
  auto dem_time = [](const DemTimings& d) {
    return d.neighbor + d.pair_contacts + d.wall_contacts + d.integrate;
  };
  const double fluid_time = (t.fluid_neighbours - before.fluid_neighbours) +
                            (t.fluid_forces - before.fluid_forces) +
                            (t.fluid_integrate - before.fluid_integrate);
  const double wall_time = t.fluid_boundary - before.fluid_boundary;
  const double solid_time = dem_time(t.dem) - dem_time(before.dem) + (t.coupling - before.coupling);
  auto per = [&](double time, std::size_t n) {
    return n ? time / (static_cast<double>(n) * steps) : 0.0;
  };
  plan.cost_fluid = per(fluid_time, counts[0]);
  plan.cost_wall = per(wall_time, counts[1]);
  plan.cost_solid = per(solid_time, counts[2]);
  const double cost_of[3] = {plan.cost_fluid, plan.cost_wall, plan.cost_solid};
  std::vector<double> w(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) w[i] = cost_of[type[i]];
  // (A periodic axis is not cut: every box spans it, as the fluid's parts do.)
  std::array<bool, 3> cut;
  for (int a = 0; a < 3; ++a) cut[a] = !scene_.run.periodic[a];
  // (On the start's cells, as the run's rebalancing bisects.)
  const decomp::Bisection b = decomp::bisect(domain_, plan.first_cell, ranks, x, w, cut);
  plan.boxes = b.boxes;
  plan.cost = b.cost;
  plan.imbalance = b.imbalance();
  plan.halo = decomp::halo_counts(b, domain_, x, plan.cell);
  plan.fluid.assign(ranks, 0);
  plan.wall.assign(ranks, 0);
  plan.solids.assign(ranks, 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::vector<long long>* by_type[3] = {&plan.fluid, &plan.wall, &plan.solids};
    ++(*by_type[type[i]])[b.part[i]];
  }
  // The start's boxes at the measured costs (the particles where they were).
  plan.first_fluid.assign(ranks, 0);
  plan.first_wall.assign(ranks, 0);
  plan.first_solids.assign(ranks, 0);
  plan.first_cost.assign(ranks, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int r = decomp::box_holding(plan.first_boxes, domain_, x[i]);
    std::vector<long long>* by_type[3] = {&plan.first_fluid, &plan.first_wall, &plan.first_solids};
    ++(*by_type[type[i]])[r];
    plan.first_cost[r] += cost_of[type[i]];
  }
  double mean = 0.0, most = 0.0;
  for (const double c : plan.first_cost) mean += c / ranks, most = std::max(most, c);
  plan.first_imbalance = mean > 0.0 ? most / mean : 1.0;
  return plan;
}

}  // namespace wetsep
