// The fluid's walls (FluidSystem, fluid_system.hpp): the wall particles sampled and those within
// reach of the fluid, the walls' poses, the one-sided particles behind thin features, and the
// kinematic keep-out that puts a fluid particle that crossed a wall surface back.
#include <algorithm>
#include <cmath>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/geometry/wall_sampling.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep::sph {

namespace {
std::uint64_t band_key(long long i, long long j, long long k) {
  const auto u = [](long long v) { return static_cast<std::uint64_t>(v + (1LL << 20)) & 0x1FFFFF; };
  return u(i) << 42 | u(j) << 21 | u(k);
}

// A wall particle of wall `index` appended to w, at rest: its reference and world positions
// (the side arrays are the caller's).
void push_wall_particle(WallParticles& w, const Vec3& x_ref, const Vec3& x, double rho0,
                        int index) {
  w.x_ref.push_back(x_ref);
  w.x.push_back(x);
  w.v_wall.push_back(Vec3::Zero());
  w.v_ghost.push_back(Vec3::Zero());
  w.p.push_back(0.0);
  w.rho.push_back(rho0);
  w.wet.push_back(1.0);
  w.wall.push_back(index);
}

}  // namespace

void FluidSystem::add_wall_particles(std::shared_ptr<const MeshWall> wall,
                                     const std::vector<Vec3>& x_ref) {
  const int index = static_cast<int>(walls_.size());
  walls_.push_back(std::move(wall));
  wall_pose_.push_back(walls_.back()->pose(wall_time_));
  WallParticles& aw = all_w_;
  for (const Vec3& r : x_ref) {
    push_wall_particle(aw, r, wall_pose_.back().to_world(r), params_.eos.rho0, index);
    for (auto* v : {&aw.side_n, &aw.side_d, &aw.side_n_ref, &aw.side_foot_ref})
      v->push_back(Vec3::Zero());
  }
  wall_selected_ = false;
  // The band of cells around the surface where keep_out_of_walls() looks.
  const MeshWall& wl = *walls_.back();
  wall_sd_.push_back(std::make_unique<SignedDistance>(wl.reference_mesh(), wl.tree()));
  band_cell_ = 2.0 * params_.dx;
  std::unordered_set<std::uint64_t> band;
  const TriMesh& m = wl.reference_mesh();
  for (const auto& t : m.triangles) {
    Vec3 lo = m.vertices[t[0]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(m.vertices[t[k]]);
      hi = hi.cwiseMax(m.vertices[t[k]]);
    }
    lo -= Vec3::Constant(params_.dx);
    hi += Vec3::Constant(params_.dx);
    std::array<long long, 3> c0, c1;
    for (int a = 0; a < 3; ++a) {
      c0[a] = static_cast<long long>(std::floor(lo[a] / band_cell_));
      c1[a] = static_cast<long long>(std::floor(hi[a] / band_cell_));
    }
    for (long long i = c0[0]; i <= c1[0]; ++i)
      for (long long j = c0[1]; j <= c1[1]; ++j)
        for (long long k = c0[2]; k <= c1[2]; ++k) band.insert(band_key(i, j, k));
  }
  wall_band_.push_back(std::move(band));
}

void FluidSystem::keep_out_of_walls(double dt) {
  const int n = static_cast<int>(p_.size());
  // Where a particle that crossed is put back: just in front of the surface (docs/models.md, "Kept
  // on the water side": farther out, the jump feeds the water energy at moving lifters).
  const double gap = 0.01 * params_.dx;
  // Each particle keeps a margin: how far it is known to be from every wall surface. It shrinks
  // by the most the particle and the wall can have closed in on each other in a step; only a
  // particle whose margin is used up is measured again.
  if (margin_.size() != p_.size()) margin_.assign(p_.size(), 0.0f);
  long long pushed = 0;
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 256) reduction(+ : pushed)
  for (int i = 0; i < n; ++i) {
    double closing = p_.v[i].norm();
    for (const WallPose& w : wall_pose_)
      closing += w.velocity_at(p_.x[i]).norm() + w.angular_velocity().norm() * margin_[i];
    const double left = margin_[i] - closing * dt;
    if (left > 0.0) {
      margin_[i] = static_cast<float>(left);
      continue;
    }
    double margin = 1e30;
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      const WallPose& wall = wall_pose_[w];
      const Vec3 r = wall.to_reference(p_.x[i]);
      if (!wall_band_[w].count(band_key(static_cast<long long>(std::floor(r.x() / band_cell_)),
                                        static_cast<long long>(std::floor(r.y() / band_cell_)),
                                        static_cast<long long>(std::floor(r.z() / band_cell_))))) {
        margin = std::min(margin, params_.dx);  // outside the band: at least dx from the surface
        continue;
      }
      Vec3 closest;
      const double d = (*wall_sd_[w])(r, &closest);
      if (d >= 0.0) {
        margin = std::min(margin, d);
        continue;
      }
      // On the solid side: back onto the water side along the surface normal there.
      const Vec3 off = r - closest;
      const double len = off.norm();
      if (!(len > 0.0)) continue;
      const Vec3 n_ref = -off / len;
      p_.x[i] = grid_.wrap(wall.to_world(closest + gap * n_ref));
      const Vec3 nw = wall.direction_to_world(n_ref);
      const Vec3 vw = wall.velocity_at(p_.x[i]);
      const double vn = (p_.v[i] - vw).dot(nw);
      if (vn < 0.0) p_.v[i] -= vn * nw;
      const double vn_half = (v_half_[i] - vw).dot(nw);
      if (vn_half < 0.0) v_half_[i] -= vn_half * nw;
      margin = 0.0;
      pushed += owns(i);
    }
    margin_[i] = static_cast<float>(margin);
  }
  pushed_back_ += pushed;
}

void FluidSystem::add_one_sided_wall_particles(const std::vector<OneSidedSample>& samples) {
  if (walls_.empty()) throw Error("one-sided wall particles need their wall first");
  const int index = static_cast<int>(walls_.size()) - 1;
  const WallPose& wall = wall_pose_.back();
  WallParticles& aw = all_w_;
  for (const OneSidedSample& o : samples) {
    push_wall_particle(aw, o.x, wall.to_world(o.x), params_.eos.rho0, index);
    aw.side_n_ref.push_back(o.normal);
    aw.side_foot_ref.push_back(o.foot);
    aw.side_n.push_back(wall.direction_to_world(o.normal));
    aw.side_d.push_back(wall.to_world(o.x) - wall.to_world(o.foot));
  }
  aw.one_sided += samples.size();
  wall_selected_ = false;
}

void FluidSystem::set_wall_time(double t) {
  wall_time_ = t;
  for (std::size_t w = 0; w < walls_.size(); ++w) wall_pose_[w] = walls_[w]->pose(t);
}

void FluidSystem::place_walls(WallParticles& w) const {
  const int nw = static_cast<int>(w.size());
  const bool one_sided = w.one_sided > 0;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int i = 0; i < nw; ++i) {
    if (!walls_[w.wall[i]]->moving()) continue;
    const WallPose& wall = wall_pose_[w.wall[i]];
    const Vec3 x = wall.to_world(w.x_ref[i]);
    w.x[i] = grid_.wrap(x);
    w.v_wall[i] = wall.velocity_at(w.x[i]);
    if (one_sided && w.side_n_ref[i].squaredNorm() > 0.0) {
      w.side_n[i] = wall.direction_to_world(w.side_n_ref[i]);
      w.side_d[i] = x - wall.to_world(w.side_foot_ref[i]);
    }
  }
}

void FluidSystem::select_wall_particles() {
  // Every wall particle placed at the walls' time; the active ones those whose cell has fluid
  // within kWallReach cells (all without gravity: their weight in the coupling is then 1 dry or
  // wet).
  WallParticles& aw = all_w_;
  place_walls(aw);
  const std::size_t na = aw.size();
  const bool dry_is_out = g_.norm() > 0.0;
  if (dry_is_out) grid_.occupied_within(kWallReach, near_wall_, near_scratch_);
  wall_active_.assign(na, 0);
  wall_index_.clear();
  for (std::size_t i = 0; i < na; ++i)
    if (!dry_is_out || near_wall_[grid_.cell_of(aw.x[i])]) {
      wall_active_[i] = 1;
      wall_index_.push_back(static_cast<int>(i));
    }
  const std::size_t nk = wall_index_.size();
  w_.for_each_field_with(aw, [&](const char*, auto& to, const auto& from, FieldUse) {
    to.resize(nk);
    for (std::size_t k = 0; k < nk; ++k) to[k] = from[wall_index_[k]];
  });
  w_.one_sided = 0;
  for (std::size_t k = 0; k < nk; ++k) w_.one_sided += w_.side_n[k].squaredNorm() > 0.0;
  wall_drift_ = 0.0;
  wall_selected_ = true;
  wall_grid_built_ = false;
  ++wall_selections_;
}

const WallParticles& FluidSystem::wall_particles() const {
  if (!all_dirty_) return all_w_;
  // The inactive ones where their walls are now, dry; the active ones as evaluated.
  WallParticles& aw = all_w_;
  place_walls(aw);
  const double dry = g_.norm() > 0.0 ? 0.0 : 1.0;
  for (std::size_t i = 0; i < aw.size(); ++i) {
    if (wall_active_.size() == aw.size() && wall_active_[i]) continue;
    aw.p[i] = 0.0;
    aw.rho[i] = params_.eos.rho0;
    aw.wet[i] = dry;
    aw.v_ghost[i] = aw.v_wall[i];
  }
  // Every field of the active ones back to its place (the field list, as select_wall_particles()
  // took them; the ones they share unchanged are copied back as they are).
  const std::size_t nk = wall_index_.size();
  aw.for_each_field_with(w_, [&](const char*, auto& to, const auto& from, FieldUse) {
    for (std::size_t k = 0; k < nk; ++k) to[wall_index_[k]] = from[k];
  });
  all_dirty_ = false;
  return all_w_;
}

}  // namespace wetsep::sph
