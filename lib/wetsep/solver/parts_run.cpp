// A run across ranks (RunOptions::transport): the solids, the fluid, or both sharing one set of
// boxes (a coupled run), stepped by parts of the domain (solid_parts.hpp, fluid_parts.hpp), the
// solids' removal counted once, and what each rank writes.
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/decomposition/bisection.hpp"
#include "wetsep/decomposition/transport.hpp"
#include "wetsep/solver/fluid_parts.hpp"
#include "wetsep/solver/run_support.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/solver/solid_parts.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep {

void Simulation::start_parts() {
  auto refuse = [&](const std::string& what) {
    throw InputError(scene_.source_path, 0, 0, "",
                     "a run across " + std::to_string(transport_->size()) +
                         " ranks does not support " + what +
                         " yet; run it as one process (without mpirun)");
  };
  if (fluid_ && solids_) {
    start_coupled_parts();
    return;
  }
  if (fluid_) {  // (periodic axes: the boxes span them whole)
    fparts_ = std::make_unique<FluidParts>(*transport_, domain_, scene_.run.periodic);
    fparts_->set_balance_rule({scene_.run.rebalance_above});
    const std::vector<Box> boxes = first_boxes(transport_->size());
    fparts_->start(*fluid_, &boxes);
    return;
  }
  if (!solids_) refuse("a scene without solids or fluid");
  parts_ = std::make_unique<SolidParts>(*transport_, domain_, scene_.run.periodic);
  parts_->set_balance_rule({scene_.run.rebalance_above});
  const std::vector<Box> boxes = first_boxes(transport_->size());
  parts_->start(*solids_, &boxes);
}

std::vector<Box> Simulation::first_boxes(int ranks, double* cell) const {
  std::vector<Vec3> x;
  if (fluid_) x = fluid_->particles().x;
  if (solids_) {
    const std::vector<Vec3>& xs = solids_->particles().x;
    x.insert(x.end(), xs.begin(), xs.end());
  }
  const double c = fluid_ ? fluid_->support_radius() : solids_ ? solids_->interaction_range() : 0.0;
  if (!(c > 0.0)) throw Error("the case has no particles to split");
  if (cell) *cell = c;
  std::array<bool, 3> cut;  // (a periodic axis is not cut: every box spans it)
  for (int a = 0; a < 3; ++a) cut[a] = !scene_.run.periodic[a];
  return decomp::bisect(domain_, c, ranks, x, std::vector<double>(x.size(), 1.0), cut).boxes;
}

void Simulation::step_parts() {
  SolidSystem& s = *solids_;
  parts_->before_step(s, dt_);
  const double t_step = wall_now();
  s.step(dt_, static_cast<double>(step_ + 1) * dt_);
  parts_->add_busy(wall_now() - t_step);
  ++step_;
  time_ = static_cast<double>(step_) * dt_;
  // Removal: each rank decides for the particles it owns; the counts are summed.
  const double t0 = wall_now();
  flag_owned_removals();  // (the step's reduction tells every rank whether one removed any)
  timings_.removal += wall_now() - t0;
  const SolidParts::StepEnd end =
      parts_->after_step(s, remove_flag_, options_.stop && options_.stop->load(), dt_);
  stop_asked_ = end.stop;
  if (end.removed) count_removals_across_ranks();
}

bool Simulation::flag_owned_removals() {
  const SolidParticles& p = solids_->particles();
  const std::size_t nz = scene_.removal_zones.size(), nc = scene_.classes.size();
  remove_flag_.assign(p.size(), 0);
  std::vector<long long>& counts = removed_counts_;  // (kept from step to step)
  counts.assign((nz + 1) * nc, 0);
  // (The step's summary holds the bounding box of the particles held: where it lies inside the
  // domain and meets no zone, none is removed.)
  const SolidSystem::StepSummary& sum = solids_->step_summary();
  bool any =
      !sum.valid || sum.n != p.size() || !(domain_.contains(sum.lo) && domain_.contains(sum.hi));
  for (const auto& z : scene_.removal_zones)
    any = any || ((sum.lo.array() <= z.box.max.array()).all() &&
                  (sum.hi.array() >= z.box.min.array()).all());
  bool removed = false;
  for (std::size_t i = 0; any && i < p.size(); ++i) {
    if (!parts_->owns(static_cast<int>(i))) continue;
    const int z = removal_zone_of(p.x[i]);
    if (z < 0) continue;
    remove_flag_[i] = 1;
    removed = true;
    ++counts[z * nc + p.cls[i]];
    if (z == static_cast<int>(nz)) continue;
    if (const auto product = scene_.removal_zones[z].product; product != RemovalZone::Product::none)
      product_mass_[product == RemovalZone::Product::sink ? 0 : 1][p.cls[i]] += p.mass[i];
  }
  return removed;
}

void Simulation::count_removals_across_ranks() {
  const std::size_t nz = scene_.removal_zones.size(), nc = scene_.classes.size();
  std::vector<long long>& counts = removed_counts_;
  transport_->sum(counts.data(), static_cast<int>(counts.size()));
  std::vector<std::vector<long long>> per_zone(nz + 1, std::vector<long long>(nc, 0));
  for (std::size_t z = 0; z <= nz; ++z)
    for (std::size_t c = 0; c < nc; ++c) per_zone[z][c] = counts[z * nc + c];
  count_removed(per_zone);
}

double Simulation::solid_seconds() const {
  const DemTimings& d = solids_->timings();
  return d.neighbor + d.pair_contacts + d.wall_contacts + d.integrate +
         (coupling_ ? coupling_->time() : 0.0);
}

void Simulation::start_coupled_parts() {
  // One set of boxes for both phases (first_boxes(): bisected on the fluid's and the solids'
  // positions, a particle each), made anew by the fluid's parts where the load says so. The
  // coupling reaches 2 h_c: the fluid held must cover an owned solid's reach (the solid up to
  // owned_reach outside the box, the wet wall particles there with the fluid one support around
  // them, the fluid's drift between hand-overs), the solids held an owned fluid particle's (its
  // drift, the solids' owned reach). With free_surface = "submerged" also the free surface at
  // every solid held (its submerged share, which the fluid fraction of the owned fluid takes):
  // from a solid up to 2 h_c beyond an owned fluid particle, the water and the wet wall particles
  // within a support and a diameter (the solids' range) of it, with the fluid one support around
  // those wall particles.
  const double range = solids_->interaction_range();
  // (Without the coupling, coupling.enabled = false, the phases share the boxes and nothing else.)
  const double reach = coupling_ ? coupling_->support_radius() : 0.0;
  const double sup = fluid_->support_radius();
  const double solid_out = SolidParts::owned_reach(range);
  const double fluid_out = FluidParts::kDrift * sup;
  fparts_ = std::make_unique<FluidParts>(*transport_, domain_, scene_.run.periodic);
  const bool shares = coupling_ && coupling_->params().surface_h > 0.0;  // (free_surface)
  fparts_->set_coupled(
      shares ? std::max(solid_out + reach + sup + fluid_out, fluid_out + reach + 2.0 * sup + range)
             : solid_out + reach + sup + fluid_out);
  parts_ = std::make_unique<SolidParts>(*transport_, domain_, scene_.run.periodic);
  parts_->set_coupled(fluid_out + reach + solid_out);
  const std::vector<Box> boxes = first_boxes(transport_->size());
  fparts_->start(*fluid_, &boxes);
  parts_->start(*solids_, &boxes);
  // The rebalancing (the fluid's parts look at the load): the solids' count and measured cost
  // (their DEM sub-steps and the coupling per owned sphere since the last look) with the fluid's,
  // and the new boxes for both.
  fparts_->set_balance_rule({scene_.run.rebalance_above});
  solid_seconds_at_look_ = solid_seconds();
  FluidParts::Partner partner;
  partner.owned = [this] { return static_cast<double>(parts_->owned()); };
  partner.load = [this](std::vector<Vec3>& x, std::vector<double>& w) {
    const double now = solid_seconds();
    const double spent = now - solid_seconds_at_look_;
    solid_seconds_at_look_ = now;
    const SolidParticles& p = solids_->particles();
    const std::size_t first = x.size();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (parts_->owns(static_cast<int>(i))) x.push_back(p.x[i]);
    const std::size_t n = x.size() - first;
    w.resize(x.size(), n ? spent / static_cast<double>(n) : 0.0);
  };
  partner.adopt = [this](const std::vector<Box>& b) { parts_->adopt_boxes(*solids_, b); };
  fparts_->set_partner(std::move(partner));
  decomp::Transport* t = transport_;
  coupling::Ownership own;
  own.solids = &solid_owned_;
  own.fluid_rank = t->rank();
  own.sum = [t](long long* v, int n) { t->sum(v, n); };
  if (coupling_) coupling_->set_ownership(std::move(own));
}

SolidParticles Simulation::owned_solids() const {
  const SolidParticles& p = solids_->particles();
  if (!parts_) return p;
  SolidParticles q;
  q.for_each_field_with(p, [&](const char*, auto& to, const auto& from, FieldUse) {
    to.clear();
    for (std::size_t i = 0; i < from.size(); ++i)
      if (parts_->owns(static_cast<int>(i))) to.push_back(from[i]);
  });
  return q;
}

sph::FluidParticles Simulation::owned_fluid() const {
  const sph::FluidParticles& p = fluid_->particles();
  if (!fparts_) return p;
  sph::FluidParticles q;
  q.for_each_field_with(p, [&](const char*, auto& to, const auto& from, FieldUse) {
    to.clear();
    if (from.size() != p.size()) return;
    for (std::size_t i = 0; i < from.size(); ++i)
      if (fluid_->owns(i)) to.push_back(from[i]);
  });
  return q;
}

}  // namespace wetsep
