// The solids' contacts with the mesh walls, the state they carry from step to step: per particle
// and wall, a broad-phase cache (where the particle was, in the wall's frame, at the last refresh;
// how far it may move before the next; the triangles within reach) and the history slots of up to
// kSlots contact patches. The force pass (forces.cpp) reads and updates it; this class keeps it
// consistent when particles are appended, renumbered, removed or handed to a shard.
#pragma once

#include <cstddef>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/decomposition/halo.hpp"
#include "wetsep/decomposition/transport.hpp"
#include "wetsep/geometry/mesh_wall.hpp"

namespace wetsep {

class WallContacts {
 public:
  static constexpr int kSlots = 6;  // contacts kept per particle and wall
  struct Slot {                     // value-initialise (Slot{}) for an empty slot
    Vec3 normal_ref;                // contact normal in the wall's frame
    Vec3 xi;
    int used;
    int unused = 0;  // the padding, named so that a checkpoint's bytes are all defined
  };
  // A contact patch found by patches(): unit normal from the wall to the sphere centre and the
  // closest point (both in the wall's frame), and the distance.
  struct Patch {
    Vec3 n_ref, c_ref;
    double distance;
  };

  // The entry of particle i and wall w.
  std::size_t entry(int i, std::size_t w) const { return static_cast<std::size_t>(i) * walls_ + w; }
  std::size_t walls() const { return walls_; }

  // Every entry of n particles with `walls` walls empty (to be refreshed at the first contact
  // test).
  void reset(std::size_t n, std::size_t walls);
  // n particles, the entries of the first ones kept (after particles were appended).
  void resize(std::size_t n);
  // Particle i's entries move to new_index[i] (dropped where it is negative); n_new particles
  // after it.
  void renumber(const std::vector<int>& new_index, std::size_t n_new);
  // A shard's entries from the whole's (`from`): those of the particles it owns, whose candidate
  // lists it takes over until give_back(); the ghosts' entries are empty (they meet no wall
  // there).
  void take_owned(WallContacts& from, const decomp::Halo& halo);
  void give_back(WallContacts& to, const decomp::Halo& halo);
  // Particle i's entries (every wall's) appended to out, and read into particle i's entries
  // (sized by reset()).
  void pack(int i, decomp::Bytes& out) const;
  void unpack(int i, decomp::BytesReader& in);
  // Particle i's entries copied from particle j's of `from` (the same walls).
  void copy_entries(int i, const WallContacts& from, int j);
  std::size_t memory_bytes() const;
  // Room after the arrays the force pass goes through (see SolidSystem::kArrayRoomBytes).
  void keep_room();

  // The broad phase of entry k for a sphere of radius r at x (the wall at `pose`): the triangles
  // within r + skin, the gap to the nearest, the move allowed before the next refresh, and
  // whether one plane is the whole contact until then.
  void refresh(std::size_t k, const MeshWall& wall, const WallPose& pose, const Vec3& x, double r,
               double skin);
  // The contact patches of entry k's sphere (radius r at q, wall frame) with the wall, at most
  // kSlots, closest first, from the candidates of the last refresh (which must hold for q).
  int patches(std::size_t k, const MeshWall& wall, const Vec3& q, double r, Patch* out) const;
  // The triangle of `tris` whose plane is the whole contact for any move of less than the skin
  // from q, or -1.
  static int plane_contact_triangle(const MeshWall& wall, const Vec3& q,
                                    const std::vector<int>& tris, double skin);

  // Per entry (the force pass reads them directly): the refresh position, the distance it may
  // move before the next, the gap to the nearest candidate minus the radius at the refresh, the
  // squared move within which nothing can touch (the budget with no candidates, gap^2 with a
  // positive gap; -1 with a contact since the refresh: no skipping), the triangle whose plane is
  // the contact or -1, and the candidate triangles.
  std::vector<Vec3> ref;
  std::vector<double> budget, gap, skip2;
  std::vector<int> plane;
  std::vector<std::vector<int>> tris;
  std::vector<Slot> slots;  // [entry * kSlots + s]

 private:
  std::size_t walls_ = 0;
  // f(this one's value, the whole's) for each value of the entries of the particles that halo
  // owns (this set being that part of `whole`).
  template <class F>
  void for_owned(const decomp::Halo& halo, WallContacts& whole, F&& f);
  // Every per-entry array once, of one or more sets of entries together: f(values per entry,
  // the empty value, the array of each set).
  template <class F, class... Sets>
  static void fields(F&& f, Sets&... s) {
    f(1, Vec3(Vec3::Zero()), s.ref...);
    f(1, -1.0, s.budget...);
    f(1, -1.0, s.gap...);
    f(1, -1.0, s.skip2...);
    f(1, -1, s.plane...);
    f(1, std::vector<int>{}, s.tris...);
    f(kSlots, Slot{Vec3::Zero(), Vec3::Zero(), 0}, s.slots...);
  }
};

}  // namespace wetsep
