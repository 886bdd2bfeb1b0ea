#include "wetsep/solver/fluid_parts.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "wetsep/core/error.hpp"
#include "wetsep/decomposition/bisection.hpp"
#include "wetsep/decomposition/ghost_records.hpp"
#include "wetsep/decomposition/rebalance.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep {

namespace {

// A ghost's state after a step, as its owner has it (the rest of what it carries, its mass and
// fluid fraction, does not change in a step of the fluid alone).
struct GhostState {
  Vec3 x, v, a;
  double rho, drho;
  static GhostState of(const sph::FluidParticles& p, int i) {
    return {p.x[i], p.v[i], p.a[i], p.rho[i], p.drho[i]};
  }
  void to(sph::FluidParticles& p, int i) const {
    p.x[i] = x, p.v[i] = v, p.a[i] = a, p.rho[i] = rho, p.drho[i] = drho;
  }
};
// The same with the pressure acceleration (a fluid coupled to solids; its fluid fraction comes
// with exchange_fraction()).
struct CoupledGhostState {
  GhostState s;
  Vec3 a_p;
  static CoupledGhostState of(const sph::FluidParticles& p, int i) {
    return {GhostState::of(p, i), p.a_p[i]};
  }
  void to(sph::FluidParticles& p, int i) const {
    s.to(p, i);
    p.a_p[i] = a_p;
  }
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

FluidParts::FluidParts(decomp::Transport& transport, const Box& domain,
                       std::array<bool, 3> periodic)
    : t_(transport), me_(transport.rank()), parts_(transport.size()), domain_(domain) {
  for (int a = 0; a < 3; ++a) cut_[a] = !periodic[a];  // (a part spans a periodic axis whole)
}

int FluidParts::owner_by_position(const Vec3& x) const {
  return decomp::box_holding(boxes_, domain_, x);
}

void FluidParts::count(const std::vector<std::vector<char>>& out) {
  for (int u = 0; u < parts_; ++u)
    if (u != me_ && !out[u].empty()) {
      ++traffic_.messages;
      traffic_.bytes += static_cast<long long>(out[u].size());
    }
}

void FluidParts::set_coupled(double halo) {
  coupled_ = true;
  coupled_halo_ = halo;
}

void FluidParts::start(sph::FluidSystem& f, const std::vector<Box>* boxes) {
  const double s = f.support_radius();
  halo_ = std::max((2.0 + 2.0 * kDrift) * s, coupled_halo_);
  cell_ = s;
  f.set_rank(me_);
  const sph::FluidParticles& p = f.particles();
  if (boxes)
    boxes_ = *boxes;
  else
    boxes_ =
        decomp::bisect(domain_, cell_, parts_, p.x, std::vector<double>(p.size(), 1.0), cut_).boxes;
  busy_ = 0.0;
  steps_since_check_ = 0;
  // Every rank holds every particle: each keeps its own and its ghosts, in their order.
  const std::size_t n = p.size();
  std::vector<char> keep(n, 0);
  std::vector<std::uint64_t> owner(n);
  for (std::size_t i = 0; i < n; ++i) {
    owner[i] = static_cast<std::uint64_t>(owner_by_position(p.x[i]));
    keep[i] = owner[i] == static_cast<std::uint64_t>(me_) ||
              decomp::within_box_halo(boxes_[me_], p.x[i], halo_);
  }
  sph::FluidParticles q;
  q.for_each_field_with(p, [&](const char*, auto& to, const auto& from, FieldUse) {
    if (from.size() != n) return;
    for (std::size_t i = 0; i < n; ++i)
      if (keep[i]) to.push_back(from[i]);
  });
  q.owner.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) q.owner.push_back(owner[i]);
  f.replace_particles(std::move(q));
  make_lists(f);
}

void FluidParts::make_lists(sph::FluidSystem& f) {
  // Every rank knows where its own particles are and who owns its ghosts: the lists, in the
  // order of the particles that both sides share, without a message.
  const sph::FluidParticles& p = f.particles();
  send_.assign(parts_, {});
  recv_.assign(parts_, {});
  owned_ = 0;
  held_ = static_cast<int>(p.size());
  for (int i = 0; i < held_; ++i) {
    const int o = static_cast<int>(p.owner[i]);
    if (o != me_) {
      recv_[o].push_back(i);
      continue;
    }
    ++owned_;
    for (int u = 0; u < parts_; ++u)
      if (u != me_ && decomp::within_box_halo(boxes_[u], p.x[i], halo_)) send_[u].push_back(i);
  }
}

void FluidParts::balance(sph::FluidSystem& f) {
  const double solids = partner_.owned ? partner_.owned() : 0.0;
  const decomp::Load load = decomp::measure_load(t_, busy_, owned_ + solids);
  last_imbalance_ = load.time;
  busy_ = 0.0;
  steps_since_check_ = 0;
  // The weights: this rank's measured cost per owned fluid particle (its neighbour search, pair
  // loop and integration since the last look) and per wet wall particle in its box (the wall
  // pass), so that a cell weighs what its particles cost.
  const sph::FluidTimings& t = f.timings();
  const std::array<double, 4> now{t.neighbours, t.boundary, t.forces, t.integrate};
  const double fluid_s = (now[0] - timings_at_check_[0]) + (now[2] - timings_at_check_[2]) +
                         (now[3] - timings_at_check_[3]);
  const double wall_s = now[1] - timings_at_check_[1];
  timings_at_check_ = now;
  if (!rule_.due(load)) return;
  const sph::FluidParticles& p = f.particles();
  const sph::WallParticles& wp = f.wall_particles();
  std::vector<Vec3> x;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.owner[i] == static_cast<std::uint64_t>(me_)) x.push_back(p.x[i]);
  const std::size_t n_fluid = x.size();
  for (std::size_t i = 0; i < wp.size(); ++i)
    if (wp.wet[i] > 0.0 && owner_by_position(wp.x[i]) == me_) x.push_back(wp.x[i]);
  const std::size_t n_wall = x.size() - n_fluid;
  const double c_fluid = n_fluid ? fluid_s / static_cast<double>(n_fluid) : 0.0;
  const double c_wall = n_wall ? wall_s / static_cast<double>(n_wall) : 0.0;
  std::vector<double> w(x.size(), c_fluid);
  std::fill(w.begin() + static_cast<std::ptrdiff_t>(n_fluid), w.end(), c_wall);
  if (partner_.load) partner_.load(x, w);

  boxes_ = decomp::bisect_gathered(t_, domain_, cell_, x, w, cut_).boxes;
  if (partner_.adopt) partner_.adopt(boxes_);
  ++rebalances_;
}

void FluidParts::hand_over(sph::FluidSystem& f) {
  ++traffic_.handovers;
  if (parts_ == 1) {
    f.sort_by_cell();
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (steps_since_check_ >= kBalanceSteps) balance(f);
  const sph::FluidParticles& p = f.particles();
  const std::size_t n = p.size();
  // Each owner sends its particles to the rank that owns them next and to the ranks whose halo
  // holds them; what it keeps itself it copies.
  std::vector<decomp::Bytes> msg(parts_);
  sph::FluidParticles q;
  const auto append = [](sph::FluidParticles& to, const sph::FluidParticles& from, std::size_t i) {
    to.for_each_field_with(from, [&](const char*, auto& a, const auto& b, FieldUse use) {
      if (use.stored) a.push_back(b[i]);
    });
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (p.owner[i] != static_cast<std::uint64_t>(me_)) continue;
    const int o = owner_by_position(p.x[i]);
    for (int u = 0; u < parts_; ++u) {
      if (u != o && !decomp::within_box_halo(boxes_[u], p.x[i], halo_)) continue;
      if (u == me_) {
        append(q, p, i);
        q.owner.push_back(static_cast<std::uint64_t>(o));
        continue;
      }
      decomp::Bytes& m = msg[u];
      m.put(o);
      p.for_each_field([&](const char*, const auto& a, FieldUse use) {
        if (use.stored) m.put(a[i]);
      });
      if (o == u) ++traffic_.migrated;
    }
  }
  std::vector<std::vector<char>> out(parts_), in;
  for (int u = 0; u < parts_; ++u) out[u] = std::move(msg[u].data);
  count(out);
  t_.exchange(out, in);
  for (int v = 0; v < parts_; ++v) {
    if (v == me_) continue;
    decomp::BytesReader r(in[v]);
    while (!r.done()) {
      q.owner.push_back(static_cast<std::uint64_t>(r.get<int>()));
      q.for_each_field([&](const char*, auto& a, FieldUse use) {
        if (use.stored) a.push_back(r.get<typename std::decay_t<decltype(a)>::value_type>());
      });
    }
  }
  for (const std::uint64_t o : q.owner)
    if (o >= static_cast<std::uint64_t>(parts_))
      throw Error("decomposition: a fluid particle handed over to rank " + std::to_string(o) +
                  " of " + std::to_string(parts_));
  f.replace_particles(std::move(q));
  f.sort_by_cell();  // (the order of the particles, at every rank)
  make_lists(f);
  traffic_.handover_s += seconds_since(t0);
}

bool FluidParts::after_step(sph::FluidSystem& f, bool stop_here) {
  ++steps_since_check_;
  const std::vector<int>& gone = f.last_removed();
  if (!gone.empty()) {  // (the same particles left at every rank that holds them)
    const int n = held_;
    new_index_.assign(n, 0);
    for (const int i : gone) new_index_[i] = -1;
    int m = 0;
    for (int i = 0; i < n; ++i)
      if (new_index_[i] == 0) new_index_[i] = m++;
    for (auto* lists : {&send_, &recv_})
      for (std::vector<int>& l : *lists) {
        std::size_t k = 0;
        for (const int i : l)
          if (new_index_[i] >= 0) l[k++] = new_index_[i];
        l.resize(k);
      }
    held_ = m;
    owned_ = 0;
    for (const std::uint64_t o : f.particles().owner)
      owned_ += o == static_cast<std::uint64_t>(me_);
  }
  return exchange(f, stop_here);
}

bool FluidParts::exchange(sph::FluidSystem& f, bool stop_here) {
  auto t0 = std::chrono::steady_clock::now();
  sph::FluidParticles& p = f.particles();
  if (static_cast<int>(p.size()) != held_)
    throw Error("decomposition: the fluid holds " + std::to_string(p.size()) +
                " particles, its lists " + std::to_string(held_));
  const auto update = [&](auto record) {
    using Record = decltype(record);
    decomp::exchange_records<Record>(
        t_, send_, recv_, update_out_, update_in_, [&](int i) { return Record::of(p, i); },
        [&](int i, const Record& r) { r.to(p, i); }, traffic_);
  };
  if (coupled_)
    update(CoupledGhostState{});
  else
    update(GhostState{});
  traffic_.update_s += seconds_since(t0);
  // The adaptive step of the whole (the owned particles' extremes), the stop and the flag.
  t0 = std::chrono::steady_clock::now();
  const std::array<double, 3> d = f.step_diagnostics();
  double m[5] = {d[0], d[1], d[2], stop_here ? 1.0 : 0.0, flag_here_ ? 1.0 : 0.0};
  t_.max(m, 5);
  f.set_step_diagnostics({m[0], m[1], m[2]});
  flag_here_ = false;
  flag_whole_ = m[4] > 0.0;
  traffic_.reduce_s += seconds_since(t0);
  return m[3] > 0.0;
}

void FluidParts::exchange_values(std::vector<Vec3>& v) {
  const auto t0 = std::chrono::steady_clock::now();
  if (static_cast<int>(v.size()) != held_)
    throw Error("decomposition: " + std::to_string(v.size()) + " values for " +
                std::to_string(held_) + " fluid particles");
  decomp::exchange_records<Vec3>(
      t_, send_, recv_, update_out_, update_in_, [&](int i) { return v[i]; },
      [&](int i, const Vec3& x) { v[i] = x; }, traffic_);
  traffic_.update_s += seconds_since(t0);
}

void FluidParts::exchange_fraction(sph::FluidSystem& f) {
  const auto t0 = std::chrono::steady_clock::now();
  sph::FluidParticles& p = f.particles();
  decomp::exchange_records<double>(
      t_, send_, recv_, update_out_, update_in_, [&](int i) { return p.eps[i]; },
      [&](int i, double e) { p.eps[i] = e; }, traffic_);
  traffic_.update_s += seconds_since(t0);
}

}  // namespace wetsep
