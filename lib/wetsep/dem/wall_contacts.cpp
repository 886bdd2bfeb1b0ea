// The DEM against mesh walls: the broad-phase cache of each particle and wall, and the contact
// patches (at most kWallSlots, one per patch of the surface) from the closest points.
#include "wetsep/dem/solid_system.hpp"

#include "wetsep/core/memory.hpp"
#include "wetsep/core/spin_barrier.hpp"

#include <omp.h>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>

#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_detail.hpp"
#include "wetsep/geometry/closest_point.hpp"
#include "wetsep/models/damping.hpp"

namespace wetsep {

void SolidSystem::refresh_wall_cache(int i, int w) {
  const std::size_t k = static_cast<std::size_t>(i) * walls_.size() + w;
  const MeshWall& wall = *walls_[w];
  const Vec3 q = wall_pose_[w].to_reference(p_.x[i]);
  const double r = p_.radius[i];
  const double reach = r + skin_;
  wc_ref_[k] = q;
  wc_tris_[k].clear();
  wc_plane_[k] = -1;
  const double d2 = wall.tree().squared_distance(q);
  if (d2 > reach * reach) {
    // Too far to touch anything until it has moved (relative to the wall) by d - r.
    wc_budget_[k] = std::sqrt(d2) - r;
    wc_gap_[k] = wc_budget_[k];
    wc_skip2_[k] = wc_budget_[k] * wc_budget_[k];
  } else {
    auto& tris = wc_tris_[k];
    wall.tree().triangles_in_box(q - Vec3::Constant(reach), q + Vec3::Constant(reach), tris);
    // Keep only the triangles really within reach (the box query returns a superset).
    const TriMesh& mesh = wall.reference_mesh();
    std::size_t kept = 0;
    double min_d2 = reach * reach;
    for (int t : tris) {
      const auto& tri = mesh.triangles[t];
      ClosestFeature feat;
      const Vec3 c = closest_point_on_triangle(q, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                               mesh.vertices[tri[2]], feat);
      const double dc2 = (q - c).squaredNorm();
      if (dc2 < reach * reach) {
        tris[kept++] = t;
        min_d2 = std::min(min_d2, dc2);
      }
    }
    // No contact is possible before the particle has moved by this gap (negative: touching).
    wc_gap_[k] = std::sqrt(min_d2) - r;
    tris.resize(kept);
    std::sort(tris.begin(), tris.end());
    wc_budget_[k] = skin_;
    wc_skip2_[k] = wc_gap_[k] > 0.0 ? wc_gap_[k] * wc_gap_[k] : -1.0;
    wc_plane_[k] = plane_contact_triangle(wall, q, tris);
  }
}

int SolidSystem::plane_contact_triangle(const MeshWall& wall, const Vec3& q,
                                        const std::vector<int>& tris) const {
  if (tris.empty()) return -1;
  const Vec3* pn = wall.plane_normals().data();
  const double* pd = wall.plane_offsets().data();
  const TriMesh& mesh = wall.reference_mesh();
  // Every candidate in one plane (the general path would keep one contact of them: the others
  // share its edges or lie in its plane)...
  const int t0 = tris[0];
  const double tol = 1e-9 * std::max(1.0, std::abs(pd[t0]));
  for (int t : tris)
    if ((pn[t] - pn[t0]).squaredNorm() > 1e-18 || std::abs(pd[t] - pd[t0]) > tol) return -1;
  // ... and the foot of the perpendicular inside one of them, at least a skin from its edges:
  // until the next refresh (a move of less than the skin) the closest point of the wall is that
  // foot.
  for (int t : tris) {
    const auto& tri = mesh.triangles[t];
    const Vec3 foot = q - (pn[t].dot(q) - pd[t]) * pn[t];
    bool inside = true;
    for (int e = 0; e < 3 && inside; ++e) {
      const Vec3& a = mesh.vertices[tri[e]];
      const Vec3& b = mesh.vertices[tri[(e + 1) % 3]];
      const Vec3& c = mesh.vertices[tri[(e + 2) % 3]];
      Vec3 m = pn[t].cross(b - a);
      const double len = m.norm();
      if (!(len > 0.0)) return -1;  // a degenerate triangle: the general path
      m /= len;
      if (m.dot(c - a) < 0.0) m = -m;  // towards the inside
      inside = m.dot(foot - a) >= skin_;
    }
    if (inside) return t;
  }
  return -1;
}

int SolidSystem::wall_patches(int i, std::size_t w, const Vec3& q, WallPatch* out) const {
  const MeshWall& wall = *walls_[w];
  const std::size_t kw = static_cast<std::size_t>(i) * walls_.size() + w;
  const auto& cand = wc_tris_[kw];
  const double r = p_.radius[i];
  if (const int t = wc_plane_[kw]; t >= 0) {
    // A flat region (see plane_contact_triangle): the contact is with the plane.
    const Vec3& n = wall.plane_normals()[t];
    const double sd = plane_distance(n, wall.plane_offsets()[t], q);
    if (sd * sd >= r * r) return 0;
    out[0].n_ref = sd >= 0.0 ? n : Vec3(-n);
    out[0].c_ref = plane_foot(q, sd, n);
    out[0].distance = std::abs(sd);
    return 1;
  }
  // Narrow phase: exact closest points on the candidate triangles.
  WallHit hits[kMaxHits];
  int nh = 0;
  const TriMesh& mesh = wall.reference_mesh();
  const Vec3* pn = wall.plane_normals().data();
  const double* pd = wall.plane_offsets().data();
  for (int t : cand) {
    // A triangle whose plane is at least r away cannot touch the sphere.
    const double sd = plane_distance(pn[t], pd[t], q);
    if (sd * sd >= r * r) continue;
    const auto& tri = mesh.triangles[t];
    ClosestFeature feat;
    Vec3 c = closest_point_on_triangle(q, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                       mesh.vertices[tri[2]], feat);
    double d2;
    if (feat.kind == ClosestFeature::Kind::face) {
      // The foot of the perpendicular, computed as the flat-region path computes it (the two
      // give the same bits).
      c = plane_foot(q, sd, pn[t]);
      d2 = sd * sd;
    } else {
      d2 = (q - c).squaredNorm();
    }
    if (d2 >= r * r) continue;
    if (nh < kMaxHits) {
      hits[nh++] = {d2, t, feat, c};
    } else {  // keep the closest kMaxHits (a mesh much finer than the contact disc)
      int far = 0;
      for (int h = 1; h < nh; ++h)
        if (hits[h].d2 > hits[far].d2) far = h;
      if (d2 < hits[far].d2) hits[far] = {d2, t, feat, c};
    }
  }
  if (nh == 0) return 0;
  // One contact per surface patch. Closest first; a hit is dropped when its edge or vertex
  // belongs to a triangle already accepted (a sphere across a shared edge or vertex), or when
  // its point lies on or behind the plane of an accepted contact (flat or convex regions).
  for (int a = 1; a < nh; ++a)  // insertion sort: a handful of hits
    for (int b = a; b > 0 && (hits[b].d2 < hits[b - 1].d2 ||
                              (hits[b].d2 == hits[b - 1].d2 && hits[b].tri < hits[b - 1].tri));
         --b)
      std::swap(hits[b], hits[b - 1]);
  int accepted[kWallSlots];
  int na = 0;
  const double tol = 1e-2 * r;
  for (int h = 0; h < nh && na < kWallSlots; ++h) {
    const WallHit& hit = hits[h];
    const auto& tri = mesh.triangles[hit.tri];
    bool keep = true;
    for (int a = 0; a < na && keep; ++a) {
      const WallHit& acc = hits[accepted[a]];
      const auto& at = mesh.triangles[acc.tri];
      auto in_acc = [&](int v) { return v == at[0] || v == at[1] || v == at[2]; };
      if (hit.feature.kind == ClosestFeature::Kind::vertex) {
        if (in_acc(tri[hit.feature.index])) keep = false;
      } else if (hit.feature.kind == ClosestFeature::Kind::edge) {
        const int e = hit.feature.index;
        if (in_acc(tri[(e + 1) % 3]) && in_acc(tri[(e + 2) % 3])) keep = false;
      }
      if (keep && (hit.c - acc.c).dot(out[a].n_ref) <= tol) keep = false;
    }
    if (!keep) continue;
    const double d = std::sqrt(hit.d2);  // a face: sqrt(sd^2) = |sd| exactly
    Vec3 nh_ref;
    if (hit.feature.kind == ClosestFeature::Kind::face)
      nh_ref =
          plane_distance(pn[hit.tri], pd[hit.tri], q) >= 0.0 ? pn[hit.tri] : Vec3(-pn[hit.tri]);
    else
      nh_ref = d > 1e-12 * r ? Vec3((q - hit.c) / d) : mesh.normal(hit.tri);
    // A finely meshed concave fillet: facets whose normals are within 30 degrees of an accepted
    // contact belong to the same patch.
    for (int a = 0; a < na && keep; ++a)
      if (nh_ref.dot(out[a].n_ref) > 0.866) keep = false;
    if (!keep) continue;
    out[na].n_ref = nh_ref;
    out[na].c_ref = hit.c;
    out[na].distance = d;
    accepted[na++] = h;
  }
  return na;
}

}  // namespace wetsep
