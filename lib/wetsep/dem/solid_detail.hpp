// What the DEM's files share and nothing else sees (not part of the library's interface).
#pragma once

#include <chrono>
#include <vector>

#include "wetsep/dem/solid_system.hpp"
#include "wetsep/geometry/closest_point.hpp"

namespace wetsep::dem_detail {

inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Small fixed-capacity list of wall contacts of one particle with one wall.
struct WallHit {
  double d2;
  int tri;
  ClosestFeature feature;
  Vec3 c;  // closest point, wall reference frame
};
constexpr int kMaxHits = 32;

// The signed distance of q from a triangle's plane and the foot of the perpendicular. Not
// inlined on purpose: the flat-region path (forces.cpp) and the general path (wall_contacts.cpp)
// must get the same bits, and inlined, the compiler may contract or vectorise each use its own
// way. Each file has its own copy (internal linkage, so that the compiler knows what the call
// clobbers), compiled from this one definition with the same flags into the same instructions.
[[gnu::noinline, maybe_unused]] static double plane_distance(const Vec3& n, double offset,
                                                             const Vec3& q) {
  return n.dot(q) - offset;
}
[[gnu::noinline, maybe_unused]] static Vec3 plane_foot(const Vec3& q, double sd, const Vec3& n) {
  return q - sd * n;
}

// Unused room kept after every array the DEM step goes through (capacity beyond the size). Two
// threads share each array, a range each, and a core's hardware prefetchers run on past the end
// of the range it goes through: at the end of an array, into whatever follows it in memory,
// often the first lines of another array, which the other thread writes in the same step. That
// thread must then win those lines back in every loop, at a cache line's round trip between the
// cores each (0.3-0.5 us where the host places them far apart). Measured on the box bench in
// that placement: two threads 2.05 s without the room, 1.96-2.00 s with 4 KiB and 1.95-1.98 s
// with 16 KiB; one thread as fast as without. See docs/performance.md.
// How much wider a shard makes the bounds of a drift it did not do yet (relative, and metres),
// so that no rounding can make a displacement larger (see kick_predict_range()).
constexpr double kShardBoundsWiden = 1.0 + 1e-9, kShardBoundsPad = 1e-12;

template <class T>
inline void keep_room_after(std::vector<T>& v) {
  constexpr std::size_t room = SolidSystem::kArrayRoomBytes;
  const std::size_t want = v.size() + (room + sizeof(T) - 1) / sizeof(T);
  // An eighth more where it must move anyway: the lists grow from build to build while the
  // spheres settle, and each move is a copy of the array made just before (box bench: 0.029 s
  // of moves without it, 0.006 s with it).
  if (v.capacity() < want) v.reserve(want + v.size() / 8);
}

}  // namespace wetsep::dem_detail

namespace wetsep {
using dem_detail::keep_room_after;
using dem_detail::kMaxHits;
using dem_detail::kShardBoundsPad;
using dem_detail::kShardBoundsWiden;
using dem_detail::now;
using dem_detail::plane_distance;
using dem_detail::plane_foot;
using dem_detail::WallHit;
}  // namespace wetsep
