// The DEM against mesh walls: the broad-phase cache of each particle and wall, the contact
// patches (at most kSlots, one per patch of the surface) from the closest points, and the
// entries' bookkeeping when particles come, go, are renumbered or handed to a shard.
#include "wetsep/dem/wall_contacts.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

#include "wetsep/core/memory.hpp"
#include "wetsep/dem/solid_detail.hpp"
#include "wetsep/geometry/closest_point.hpp"

namespace wetsep {

void WallContacts::reset(std::size_t n, std::size_t walls) {
  walls_ = walls;
  fields([&](int per, const auto& empty, auto& a) { a.assign(n * walls_ * per, empty); }, *this);
}

void WallContacts::resize(std::size_t n) {
  fields([&](int per, const auto& empty, auto& a) { a.resize(n * walls_ * per, empty); }, *this);
}

void WallContacts::renumber(const std::vector<int>& new_index, std::size_t n_new) {
  const std::size_t nw = walls_;
  if (nw == 0) return;
  fields(
      [&](int per, const auto& empty, auto& a) {
        std::decay_t<decltype(a)> b(n_new * nw * per, empty);
        for (std::size_t i = 0; i < new_index.size(); ++i) {
          if (new_index[i] < 0) continue;
          const std::size_t from = i * nw * per, to = new_index[i] * nw * per;
          for (std::size_t k = 0; k < nw * per; ++k) std::swap(b[to + k], a[from + k]);
        }
        a.swap(b);
      },
      *this);
}

namespace {
// Entry value `from` into `to`: the candidate lists by swapping (handed over and back without a
// copy), the rest by copying.
template <class T>
void hand_over(T& to, T& from) {
  if constexpr (std::is_same_v<T, std::vector<int>>)
    to.swap(from);
  else
    to = from;
}
}  // namespace

template <class F>
void WallContacts::for_owned(const decomp::Halo& halo, WallContacts& whole, F&& f) {
  const std::size_t nw = walls_;
  fields(
      [&](int per, const auto&, auto& mine, auto& theirs) {
        for (int l = halo.owned_begin; l < halo.owned_end; ++l) {
          const std::size_t a = static_cast<std::size_t>(halo.global[l]) * nw * per;
          const std::size_t b = l * nw * per;
          for (std::size_t k = 0; k < nw * per; ++k) f(mine[b + k], theirs[a + k]);
        }
      },
      *this, whole);
}

void WallContacts::take_owned(WallContacts& from, const decomp::Halo& halo) {
  reset(halo.global.size(), from.walls_);
  for_owned(halo, from, [](auto& mine, auto& whole) { hand_over(mine, whole); });
}

void WallContacts::give_back(WallContacts& to, const decomp::Halo& halo) {
  for_owned(halo, to, [](auto& mine, auto& whole) { hand_over(whole, mine); });
}

void WallContacts::pack(int i, decomp::Bytes& out) const {
  const std::size_t nw = walls_;
  fields(
      [&](int per, const auto&, const auto& a) {
        for (std::size_t k = 0; k < nw * per; ++k) {
          const auto& v = a[static_cast<std::size_t>(i) * nw * per + k];
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::vector<int>>)
            out.put_vector(v);
          else
            out.put(v);
        }
      },
      *this);
}

void WallContacts::unpack(int i, decomp::BytesReader& in) {
  const std::size_t nw = walls_;
  fields(
      [&](int per, const auto&, auto& a) {
        for (std::size_t k = 0; k < nw * per; ++k) {
          auto& v = a[static_cast<std::size_t>(i) * nw * per + k];
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, std::vector<int>>)
            v = in.get_vector<int>();
          else
            v = in.get<T>();
        }
      },
      *this);
}

void WallContacts::copy_entries(int i, const WallContacts& from, int j) {
  const std::size_t nw = walls_;
  fields(
      [&](int per, const auto&, auto& mine, const auto& theirs) {
        const std::size_t a = static_cast<std::size_t>(i) * nw * per;
        const std::size_t b = static_cast<std::size_t>(j) * nw * per;
        for (std::size_t k = 0; k < nw * per; ++k) mine[a + k] = theirs[b + k];
      },
      *this, from);
}

std::size_t WallContacts::memory_bytes() const {
  std::size_t b = 0;
  fields([&](int, const auto&, const auto& a) { b += vector_bytes(a); }, *this);
  for (const auto& t : tris) b += vector_bytes(t);
  return b;
}

void WallContacts::keep_room() {
  fields(
      [](int, const auto&, auto& a) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(a)>, std::vector<std::vector<int>>>)
          keep_room_after(a);  // (the candidate lists are not gone through in order)
      },
      *this);
}

void WallContacts::refresh(std::size_t k, const MeshWall& wall, const WallPose& pose, const Vec3& x,
                           double r, double skin) {
  const Vec3 q = pose.to_reference(x);
  const double reach = r + skin;
  ref[k] = q;
  tris[k].clear();
  plane[k] = -1;
  const double d2 = wall.tree().squared_distance(q);
  if (d2 > reach * reach) {
    // Too far to touch anything until it has moved (relative to the wall) by d - r.
    budget[k] = std::sqrt(d2) - r;
    gap[k] = budget[k];
    skip2[k] = budget[k] * budget[k];
  } else {
    auto& cand = tris[k];
    wall.tree().triangles_in_box(q - Vec3::Constant(reach), q + Vec3::Constant(reach), cand);
    // Keep only the triangles really within reach (the box query returns a superset).
    const TriMesh& mesh = wall.reference_mesh();
    std::size_t kept = 0;
    double min_d2 = reach * reach;
    for (int t : cand) {
      const auto& tri = mesh.triangles[t];
      ClosestFeature feat;
      const Vec3 c = closest_point_on_triangle(q, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                               mesh.vertices[tri[2]], feat);
      const double dc2 = (q - c).squaredNorm();
      if (dc2 < reach * reach) {
        cand[kept++] = t;
        min_d2 = std::min(min_d2, dc2);
      }
    }
    // No contact is possible before the particle has moved by this gap (negative: touching).
    gap[k] = std::sqrt(min_d2) - r;
    cand.resize(kept);
    std::sort(cand.begin(), cand.end());
    budget[k] = skin;
    skip2[k] = gap[k] > 0.0 ? gap[k] * gap[k] : -1.0;
    plane[k] = plane_contact_triangle(wall, q, cand, skin);
  }
}

int WallContacts::plane_contact_triangle(const MeshWall& wall, const Vec3& q,
                                         const std::vector<int>& tris, double skin) {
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
      inside = m.dot(foot - a) >= skin;
    }
    if (inside) return t;
  }
  return -1;
}

int WallContacts::patches(std::size_t kw, const MeshWall& wall, const Vec3& q, double r,
                          Patch* out) const {
  const auto& cand = tris[kw];
  if (const int t = plane[kw]; t >= 0) {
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
  int accepted[kSlots];
  int na = 0;
  const double tol = 1e-2 * r;
  for (int h = 0; h < nh && na < kSlots; ++h) {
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
