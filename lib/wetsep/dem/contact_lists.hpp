// The solids' pair lists and the state they carry from step to step: the Verlet list with each
// pair's tangential history, its mirrors and owned entries, the near list (the pairs a step
// tests), and the per-entry slots through which a pair's force goes from its owner to its
// partner. The neighbour search (neighbor_lists.cpp) fills the rows in; the force pass
// (forces.cpp) reads and updates them; this class keeps them consistent.
//
// The list is full (each pair appears for both particles), CSR, sorted by j. Each pair is
// evaluated once, by its owner (the lower index), which writes the result into its own entry
// only; a second pass sums, for each particle in list order, its own entries and (negated) the
// owner's entry of the pairs it does not own, found through the mirror index. Threads write only
// their own particles' entries: no atomics, no false sharing, and the result does not depend on
// the number of threads.
#pragma once

#include <cstddef>
#include <exception>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/neighbors/cell_grid.hpp"

namespace wetsep {

class ContactLists {
 public:
  // An owned entry: the entry, the owner, the partner and the partner's entry, side by side for
  // the contact test.
  struct OwnedEntry {
    int k, i, j, mk;
  };
  // In the partner's entry of a pair: the pair's force on the owner and ft x n, written together
  // by the owner, read together by the partner.
  struct SlotForce {
    Vec3 f, c;
  };
  // One thread's rows of a neighbour search by a team: row starts within j, the rows, their
  // history, and what the search threw.
  struct RowPart {
    std::vector<int> start, j;
    std::vector<Vec3> xi;
    std::exception_ptr error;
  };

  // The rows in new_start/new_j/new_xi become the list (swapped in).
  void adopt_new_rows();
  // The mirrors, the owned and partners' entries, and the slots of a new list: every pair in
  // the open state but for those with history (in contact at the last evaluation).
  void make_mirrors();
  // slot_on from the history, in both entries of a pair.
  void mark_contacts_on();
  // The list in a new numbering of the particles (perm[new] = old, new_index[old] = new), sorted
  // by j again, the history with the pair's owner in the new numbering.
  void renumber(const std::vector<int>& perm, const std::vector<int>& new_index);
  // Room for the near list of n particles, then its rows: the owned entries of the owners
  // [b, e), then their partners' entries (after all owners'), each thread those of its own.
  // x, r: the particles' positions and radii; periodic: the grid for the minimum image, or null.
  // Pairs of two ghosts are left out where owner i < own_b (a shard's: see the .cpp).
  void size_near(int n);
  void build_near_owned(int b, int e, const Vec3* x, const double* r, const CellGrid* periodic,
                        int own_b, int own_e);
  void build_near_partners(int b, int e, const Vec3* x);
  std::size_t memory_bytes() const;
  // Room after the arrays the force pass goes through (see SolidSystem::kArrayRoomBytes).
  void keep_room();

  // The Verlet list: rows, partners, the pair's tangential history (in the owner's entry); the
  // same pair's entry in the partner's row, and the first entry of i with j > i (the pairs i
  // owns).
  std::vector<int> nbr_start, nbr_j;
  std::vector<Vec3> nbr_xi;
  std::vector<int> nbr_mirror, nbr_own_start;
  // The owned entries of all particles in one flat list, i's are [owned_start[i],
  // owned_start[i + 1]); the partners' entries likewise.
  std::vector<int> owned_start;
  std::vector<OwnedEntry> owned;
  std::vector<int> partner_start, partner_k;
  // The same for the near entries only: pairs within near_gap at the positions x_near, or in
  // contact at the evaluation before. The contact test of a step runs over these (use_near; all
  // owned entries in compute_forces()); the list is made again from the positions of the step
  // once some pair can have closed by near_gap since x_near (and after every build). A
  // particle's entries are [near_start, near_end) and [near_partner_start, near_partner_end).
  std::vector<int> near_start, near_end;
  std::vector<OwnedEntry> near;
  std::vector<int> near_partner_start, near_partner_end, near_partner_k;
  std::vector<int> near_flag;  // per partner entry: its pair is near (int: see slot_on)
  std::vector<Vec3> x_near;
  double near_gap = 0.0;
  bool near_stale = true, use_near = false;
  int near_team = 0;  // the team that made the near list in pieces (0: in one piece)
  // Per list entry of a pair i < j: in i's entry (the owner's) on = in contact; in j's entry
  // (the partner's) the pair's force on i, ft x n and rolling torque, and on again.
  std::vector<SlotForce> slot_fc;
  std::vector<Vec3> slot_m;
  std::vector<int> slot_on;        // int, not char: a char store may alias anything
  std::vector<Vec3> own_f, own_t;  // per particle: the sums over the pairs it owns
  std::vector<int> own_c;
  // Positions at the last build; whether a build is due; whether the mirrors are left to the
  // next force evaluation.
  std::vector<Vec3> x_at_build;
  bool need_rebuild = true, mirrors_stale = false;
  // The rows of the next build (scratch), and the threads' parts of a search by a team.
  std::vector<int> new_start, new_j;
  std::vector<Vec3> new_xi;
  std::vector<RowPart> row_parts;
  bool rows_by_team = false;
};

}  // namespace wetsep
