#include "wetsep/solver/solid_parts.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "wetsep/core/error.hpp"
#include "wetsep/decomposition/bisection.hpp"
#include "wetsep/decomposition/ghost_records.hpp"
#include "wetsep/decomposition/rebalance.hpp"

namespace wetsep {

namespace {

// A ghost's state after a step, as its owner has it.
struct GhostState {
  Vec3 x, v, omega, force, torque;
  int contacts;
  int removed;  // by its owner, after this step
};

// A particle handed over: its place in the order, its new owner and its packed state.
struct Arrival {
  long long order_cell;
  std::uint64_t id;
  int owner;
  SolidSystem::ParticleSource source;  // (its own that a rank keeps: the index, no pack)
};

std::vector<std::pair<std::uint64_t, int>> index_by_id(const SolidParticles& p) {
  std::vector<std::pair<std::uint64_t, int>> by_id(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) by_id[i] = {p.id[i], static_cast<int>(i)};
  std::sort(by_id.begin(), by_id.end());
  return by_id;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int find_id(const std::vector<std::pair<std::uint64_t, int>>& by_id, std::uint64_t id) {
  auto it = std::lower_bound(by_id.begin(), by_id.end(), std::make_pair(id, -1));
  return it != by_id.end() && it->first == id ? it->second : -1;
}

}  // namespace

SolidParts::SolidParts(decomp::Transport& transport, const Box& domain,
                       std::array<bool, 3> periodic)
    : t_(transport), me_(transport.rank()), parts_(transport.size()), domain_(domain) {
  for (int a = 0; a < 3; ++a) cut_[a] = !periodic[a];
}

int SolidParts::owned() const {
  return static_cast<int>(std::count(owner_.begin(), owner_.end(), me_));
}

int SolidParts::owner_by_position(const Vec3& x) const {
  return decomp::box_holding(boxes_, domain_, x);
}

bool SolidParts::within_halo(const Vec3& x, int u) const {
  return decomp::within_box_halo(boxes_[u], x, halo_);
}

void SolidParts::count(const std::vector<std::vector<char>>& out) {
  for (int u = 0; u < parts_; ++u)
    if (u != me_ && !out[u].empty()) {
      ++traffic_.messages;
      traffic_.bytes += static_cast<long long>(out[u].size());
    }
}

void SolidParts::set_coupled(double halo) {
  coupled_halo_ = halo;
  rule_.time_above = std::numeric_limits<double>::infinity();
}

void SolidParts::start(SolidSystem& s, const std::vector<Box>* boxes) {
  s.set_build_on_move(true);
  // A rigid class's velocity from the momentum of the particles each rank owns, summed exactly.
  if (s.has_rigid_classes())
    s.set_rigid_parts({&owner_, me_, [this](long long* w, int n) { t_.sum(w, n); }});
  const SolidParticles& p = s.particles();
  const double range = s.interaction_range();
  // Between two builds a particle moves by at most kMigrationMove ranges and one step's drift
  // (held below a quarter range in before_step()).
  halo_ = std::max(dem_halo(range), coupled_halo_);
  cell_ = range;
  busy_ = 0.0;
  steps_since_check_ = 0;
  if (boxes)
    boxes_ = *boxes;
  else
    boxes_ =
        decomp::bisect(domain_, cell_, parts_, p.x, std::vector<double>(p.size(), 1.0), cut_).boxes;
  const int n = static_cast<int>(p.size());
  std::vector<char> drop(n, 0);
  std::vector<int> owner;
  for (int i = 0; i < n; ++i) {
    const int o = owner_by_position(p.x[i]);
    if (o == me_ || within_halo(p.x[i], me_))
      owner.push_back(o);
    else
      drop[i] = 1;
  }
  s.remove(drop);
  owner_ = std::move(owner);
  have_next_ = false;
  // Every rank knows where every particle is: the lists without a message.
  send_.assign(parts_, {});
  recv_.assign(parts_, {});
  for (int i = 0; i < static_cast<int>(owner_.size()); ++i) {
    if (owner_[i] != me_) {
      recv_[owner_[i]].push_back(i);
      continue;
    }
    for (int u = 0; u < parts_; ++u)
      if (u != me_ && within_halo(s.particles().x[i], u)) send_[u].push_back(i);
  }
}

double SolidParts::reduce_next(SolidSystem& s, double dt, double flag_a, double flag_b) {
  const auto t0 = std::chrono::steady_clock::now();
  const verlet::DriftBounds own = s.predict_drift(dt);
  // The largest of each over the ranks (lo by its negative), with one step's largest drift and
  // the flags.
  const SolidParticles& p = s.particles();
  double step2 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 a = (p.force[i] + p.f_ext[i]) * p.inv_mass[i];
    step2 = std::max(step2, (dt * (p.v[i] + 0.5 * dt * a)).squaredNorm());
  }
  double m[12] = {own.max_d2, own.max_n2, own.hi[0],  own.hi[1], own.hi[2],
                  -own.lo[0], -own.lo[1], -own.lo[2], step2,     s.lists_stale() ? 1.0 : 0.0,
                  flag_a,     flag_b};
  t_.max(m, 12);
  next_ = {m[0], m[1], {-m[5], -m[6], -m[7]}, {m[2], m[3], m[4]}};
  // One step's drift stays well inside the halo's margin (a quarter range).
  const double quarter = 0.25 * s.interaction_range();
  if (!(m[8] < quarter * quarter))
    throw Error("DEM: a particle moves " + std::to_string(std::sqrt(m[8])) +
                " m in one step, more than a quarter of the interaction range (" +
                std::to_string(quarter) + " m): the decomposed run's halos do not hold it");
  next_due_ = s.lists_due(next_, m[9] > 0.0);
  have_next_ = true;
  next_flags_[0] = m[10];
  next_flags_[1] = m[11];
  traffic_.reduce_s += seconds_since(t0);
  return m[10];
}

void SolidParts::before_step(SolidSystem& s, double dt) {
  if (!have_next_) reduce_next(s, dt);
  have_next_ = false;
  s.use_drift_bounds(&next_);
  ++steps_since_check_;
  // (Handed over since the last build, at the start or by new boxes: the step builds the lists,
  // with the history of the pairs the hand-over kept; another hand-over before it would find no
  // lists to take that history from.)
  if (!next_due_ || unbuilt_) return;
  if (parts_ > 1 && steps_since_check_ >= kBalanceSteps) balance(s);
  hand_over(s);
}

void SolidParts::balance(SolidSystem& s) {
  const decomp::Load load = decomp::measure_load(t_, busy_, owned());
  last_imbalance_ = load.time;
  busy_ = 0.0;
  steps_since_check_ = 0;
  // New boxes where the time is out of balance because the particles are: a rank slower for
  // another reason (a busy core) would only push its particles back and forth.
  if (!rule_.due(load)) return;
  const SolidParticles& p = s.particles();
  std::vector<Vec3> x;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (owner_[i] == me_) x.push_back(p.x[i]);
  boxes_ = decomp::bisect_gathered(t_, domain_, cell_, x, std::vector<double>(x.size(), 1.0), cut_)
               .boxes;
  ++rebalances_;
}

void SolidParts::hand_over(SolidSystem& s) {
  ++traffic_.handovers;
  if (parts_ == 1) return;  // (every particle stays: the step makes the lists as it is due to)
  const auto t0 = std::chrono::steady_clock::now();
  const SolidParticles& p = s.particles();
  std::vector<decomp::Bytes> msg(parts_);
  std::vector<Arrival> arrivals;  // (this rank's own that it keeps, then what the others send)
  decomp::Bytes one;
  for (int i = 0; i < static_cast<int>(p.size()); ++i) {
    if (owner_[i] != me_) continue;
    const int o = owner_by_position(p.x[i]);
    one.data.clear();
    for (int u = 0; u < parts_; ++u) {
      if (u != o && !within_halo(p.x[i], u)) continue;
      if (u == me_) {
        arrivals.push_back({p.order_cell[i], p.id[i], o, {i, nullptr, 0}});
        continue;
      }
      if (one.data.empty()) s.pack_particle(i, one);
      decomp::Bytes& m = msg[u];
      m.put(p.order_cell[i]);
      m.put(p.id[i]);
      m.put(o);
      m.put<std::uint64_t>(one.data.size());
      m.data.insert(m.data.end(), one.data.begin(), one.data.end());
      if (o == u) ++traffic_.migrated;
    }
  }
  std::vector<std::vector<char>> out(parts_);
  for (int u = 0; u < parts_; ++u) out[u] = std::move(msg[u].data);
  count(out);
  std::vector<std::vector<char>> in;
  t_.exchange(out, in);
  for (int v = 0; v < parts_; ++v) {
    if (v == me_) continue;
    const std::vector<char>& m = in[v];
    constexpr std::size_t head =
        sizeof(long long) + sizeof(std::uint64_t) + sizeof(int) + sizeof(std::uint64_t);
    for (std::size_t at = 0; at < m.size();) {
      if (m.size() - at < head) throw Error("decomposition: a hand-over message ended early");
      decomp::BytesReader r(m.data() + at, head);
      Arrival a{};
      a.order_cell = r.get<long long>();
      a.id = r.get<std::uint64_t>();
      a.owner = r.get<int>();
      a.source.size = r.get<std::uint64_t>();
      at += head;
      if (a.source.size > m.size() - at)
        throw Error("decomposition: a hand-over message ended early");
      a.source.data = m.data() + at;
      at += a.source.size;
      arrivals.push_back(a);
    }
  }
  std::sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) {
    return a.order_cell != b.order_cell ? a.order_cell < b.order_cell : a.id < b.id;
  });
  std::vector<SolidSystem::ParticleSource> from;
  owner_.clear();
  for (const Arrival& a : arrivals) {
    from.push_back(a.source);
    owner_.push_back(a.owner);
  }
  s.replace_particles(from);
  make_lists(s);
  unbuilt_ = true;
  traffic_.handover_s += seconds_since(t0);
}

void SolidParts::make_lists(SolidSystem& s) {
  const SolidParticles& p = s.particles();
  recv_.assign(parts_, {});
  send_.assign(parts_, {});
  for (int i = 0; i < static_cast<int>(owner_.size()); ++i)
    if (owner_[i] != me_) recv_[owner_[i]].push_back(i);
  // Each owner learns which of its particles each rank holds (in the order of the particles,
  // which both sides share).
  std::vector<std::vector<char>> out(parts_), in;
  for (int u = 0; u < parts_; ++u) {
    if (recv_[u].empty()) continue;
    decomp::Bytes b;
    std::vector<std::uint64_t> ids;
    for (const int i : recv_[u]) ids.push_back(p.id[i]);
    b.put_vector(ids);
    out[u] = std::move(b.data);
  }
  count(out);
  t_.exchange(out, in);
  const auto by_id = index_by_id(p);
  for (int v = 0; v < parts_; ++v) {
    if (v == me_ || in[v].empty()) continue;
    decomp::BytesReader r(in[v]);
    for (const std::uint64_t id : r.get_vector<std::uint64_t>()) {
      const int i = find_id(by_id, id);
      if (i < 0 || owner_[i] != me_)
        throw Error("decomposition: rank " + std::to_string(v) + " holds particle " +
                    std::to_string(id) + " as a ghost of rank " + std::to_string(me_) +
                    ", which does not own it");
      send_[v].push_back(i);
    }
  }
}

SolidParts::StepEnd SolidParts::after_step(SolidSystem& s, const std::vector<char>& remove,
                                           bool stop_here, double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  SolidParticles& p = s.particles();
  s.use_drift_bounds(nullptr);
  unbuilt_ = false;  // (the step built the lists it was due to)
  // The ghosts' state, a record each (decomposition/ghost_records.hpp).
  const int n = static_cast<int>(p.size());
  std::vector<char>& flag = flag_;
  flag.assign(n, 0);
  bool removed_here = false;
  for (int i = 0; i < n; ++i)
    if (owner_[i] == me_ && remove[i]) flag[i] = 1, removed_here = true;
  bool any = removed_here;
  decomp::exchange_records<GhostState>(
      t_, send_, recv_, update_out_, update_in_,
      [&](int i) {
        return GhostState{p.x[i],      p.v[i],        p.omega[i], p.force[i],
                          p.torque[i], p.contacts[i], remove[i]};
      },
      [&](int i, const GhostState& st) {
        p.x[i] = st.x;
        p.v[i] = st.v;
        p.omega[i] = st.omega;
        p.force[i] = st.force;
        p.torque[i] = st.torque;
        p.contacts[i] = st.contacts;
        if (st.removed) flag[i] = 1, any = true;
      },
      traffic_);
  traffic_.update_s += seconds_since(t0);
  if (any) drop(s, flag);
  StepEnd end;
  end.removed = reduce_next(s, dt, removed_here ? 1.0 : 0.0, stop_here ? 1.0 : 0.0) > 0.0;
  end.stop = next_flags_[1] > 0.0;
  return end;
}

void SolidParts::adopt_boxes(SolidSystem& s, const std::vector<Box>& boxes) {
  boxes_ = boxes;
  ++rebalances_;
  hand_over(s);
  have_next_ = false;
}

void SolidParts::complete_coupling(std::vector<double>& shepard, std::vector<double>& share,
                                   std::vector<Vec3>& force, std::vector<Vec3>& drag,
                                   std::vector<Vec3>& pressure_force) {
  struct Shares {
    Vec3 force, drag, pressure;
    double shepard, share;
  };
  const auto t0 = std::chrono::steady_clock::now();
  decomp::exchange_records<Shares>(
      t_, send_, recv_, update_out_, update_in_,
      [&](int i) {
        return Shares{force[i], drag[i], pressure_force[i], shepard[i], share[i]};
      },
      [&](int i, const Shares& r) {
        force[i] = r.force;
        drag[i] = r.drag;
        pressure_force[i] = r.pressure;
        shepard[i] = r.shepard;
        share[i] = r.share;
      },
      traffic_);
  traffic_.update_s += seconds_since(t0);
}

void SolidParts::adopt_appended(SolidSystem& s, int first) {
  const SolidParticles& p = s.particles();
  const int n = static_cast<int>(p.size());
  if (first != static_cast<int>(owner_.size()))
    throw Error("decomposition: " + std::to_string(n - first) + " particles appended after " +
                std::to_string(first) + ", but the parts know of " + std::to_string(owner_.size()));
  std::vector<char> drop(n, 0);
  bool any_dropped = false;
  for (int i = first; i < n; ++i) {
    const int o = owner_by_position(p.x[i]);
    if (o != me_ && !within_halo(p.x[i], me_)) {
      drop[i] = 1;
      any_dropped = true;
      continue;
    }
    // (kept: its index once the others are gone)
    const int k = static_cast<int>(owner_.size());
    owner_.push_back(o);
    if (o != me_) {
      recv_[o].push_back(k);
      continue;
    }
    for (int u = 0; u < parts_; ++u)
      if (u != me_ && within_halo(p.x[i], u)) send_[u].push_back(k);
  }
  if (any_dropped) s.remove(drop);
  have_next_ = false;
}

void SolidParts::remove_owned(SolidSystem& s, const std::vector<char>& remove) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(owner_.size());
  std::vector<char>& flag = flag_;
  flag.assign(n, 0);
  for (int i = 0; i < n; ++i)
    if (owner_[i] == me_ && remove[i]) flag[i] = 1;
  decomp::exchange_records<char>(
      t_, send_, recv_, update_out_, update_in_, [&](int i) { return flag[i]; },
      [&](int i, char r) { flag[i] = r; }, traffic_);
  traffic_.update_s += seconds_since(t0);
  drop(s, flag);
  have_next_ = false;
}

void SolidParts::drop(SolidSystem& s, const std::vector<char>& flag) {
  const int n = static_cast<int>(flag.size());
  std::vector<int> new_index(n, -1);
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (!flag[i]) new_index[i] = m++;
  s.remove(flag);
  std::vector<int> owner(m);
  for (int i = 0; i < n; ++i)
    if (new_index[i] >= 0) owner[new_index[i]] = owner_[i];
  owner_.swap(owner);
  for (auto* lists : {&send_, &recv_})
    for (std::vector<int>& l : *lists) {
      std::vector<int> kept;
      for (const int i : l)
        if (new_index[i] >= 0) kept.push_back(new_index[i]);
      l.swap(kept);
    }
}

void SolidParts::sort_by_cell(SolidSystem& s) {
  const Box own = s.particle_cloud();
  double m[6] = {own.max.x(), own.max.y(), own.max.z(), -own.min.x(), -own.min.y(), -own.min.z()};
  t_.max(m, 6);
  const Box cloud{Vec3(-m[3], -m[4], -m[5]), Vec3(m[0], m[1], m[2])};
  // The lists by id across the renumbering.
  const SolidParticles& p = s.particles();
  std::vector<std::pair<std::uint64_t, int>> owner_of_id(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) owner_of_id[i] = {p.id[i], owner_[i]};
  std::vector<std::vector<std::uint64_t>> send_ids(parts_), recv_ids(parts_);
  for (int u = 0; u < parts_; ++u) {
    for (const int i : send_[u]) send_ids[u].push_back(p.id[i]);
    for (const int i : recv_[u]) recv_ids[u].push_back(p.id[i]);
  }
  s.sort_by_cell(&cloud);
  have_next_ = false;  // (made again before the next step)
  const auto by_id = index_by_id(s.particles());
  for (const auto& [id, o] : owner_of_id) owner_[find_id(by_id, id)] = o;
  for (int u = 0; u < parts_; ++u) {
    for (auto [ids, list] :
         {std::pair{&send_ids[u], &send_[u]}, std::pair{&recv_ids[u], &recv_[u]}}) {
      list->clear();
      for (const std::uint64_t id : *ids) list->push_back(find_id(by_id, id));
      std::sort(list->begin(), list->end());
    }
  }
}

}  // namespace wetsep
