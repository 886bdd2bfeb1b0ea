// The solids' pair lists (contact_lists.hpp): mirrors and owned entries, the near list, the
// renumbering, and the bookkeeping of their memory.
#include "wetsep/dem/contact_lists.hpp"

#include <algorithm>
#include <utility>

#include "wetsep/core/error.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/dem/solid_detail.hpp"

namespace wetsep {

void ContactLists::adopt_new_rows() {
  nbr_start.swap(new_start);
  nbr_j.swap(new_j);
  nbr_xi.swap(new_xi);
}

void ContactLists::make_mirrors() {
  const int n = static_cast<int>(nbr_start.size()) - 1;
  nbr_mirror.resize(nbr_j.size());
  nbr_own_start.resize(n);
  // The lists are sorted: going through the owners i in order, the entry of i in j's list is
  // the next one not yet taken there (cursor[j]), if the lists are symmetric.
  std::vector<int>& cursor = new_start;  // (scratch)
  cursor.assign(nbr_start.begin(), nbr_start.end() - 1);
  for (int i = 0; i < n; ++i) {
    const int k_end = nbr_start[i + 1];
    int own = k_end;  // the first entry with j > i
    for (int k = k_end - 1; k >= nbr_start[i] && nbr_j[k] > i; --k) own = k;
    nbr_own_start[i] = own;
    for (int k = nbr_start[i]; k < k_end; ++k) {
      const int j = nbr_j[k];
      const int c = cursor[j]++;
      if (c >= nbr_start[j + 1] || nbr_j[c] != i)
        throw Error("DEM: neighbour lists are not symmetric");
      nbr_mirror[k] = c;
    }
  }
  owned_start.assign(n + 1, 0);
  owned.clear();
  for (int i = 0; i < n; ++i) {
    owned_start[i] = static_cast<int>(owned.size());
    for (int k = nbr_own_start[i]; k < nbr_start[i + 1]; ++k)
      owned.push_back({k, i, nbr_j[k], nbr_mirror[k]});
  }
  owned_start[n] = static_cast<int>(owned.size());
  partner_start.resize(n + 1);
  partner_k.clear();
  for (int i = 0; i < n; ++i) {
    partner_start[i] = static_cast<int>(partner_k.size());
    for (int k = nbr_start[i]; k < nbr_own_start[i]; ++k) partner_k.push_back(k);
  }
  partner_start[n] = static_cast<int>(partner_k.size());
  near_stale =
      true;  // built from the final state by the next step (SolidSystem::build_near_list())
  // A new list starts with every pair "open"; on[] says which had a contact last evaluation.
  slot_on.assign(nbr_j.size(), 0);
  mark_contacts_on();
  // An entry holds the pair's force while in contact and zero otherwise (the pair loop's
  // invariant); the next force evaluation fills the contacts in.
  slot_fc.assign(nbr_j.size(), SlotForce{Vec3::Zero(), Vec3::Zero()});
  slot_m.assign(nbr_j.size(), Vec3::Zero());
  mirrors_stale = false;
}

void ContactLists::mark_contacts_on() {
  // A pair with history (in its owner's entry) was in contact: both entries say so, the
  // partner's for its count (the pair loop updates them only where the contact opens or
  // closes, so a contact that goes on through a new list would otherwise not be counted).
  for (std::size_t k = 0; k < nbr_xi.size(); ++k) slot_on[k] = nbr_xi[k].squaredNorm() > 0.0;
  for (std::size_t k = 0; k < nbr_xi.size(); ++k)
    if (slot_on[k]) slot_on[nbr_mirror[k]] = 1;
}

void ContactLists::renumber(const std::vector<int>& perm, const std::vector<int>& new_index) {
  const int n = static_cast<int>(perm.size());
  // Neighbour lists in the new numbering, sorted by j again.
  std::vector<int> s2(n + 1, 0), j2;
  std::vector<Vec3> xi2;
  j2.reserve(nbr_j.size());
  xi2.reserve(nbr_j.size());
  std::vector<std::pair<int, Vec3>> seg;
  for (int i = 0; i < n; ++i) {
    const int o = perm[i];
    s2[i] = static_cast<int>(j2.size());
    seg.clear();
    for (int k = nbr_start[o]; k < nbr_start[o + 1]; ++k)
      seg.emplace_back(new_index[nbr_j[k]], nbr_xi[k]);
    std::sort(seg.begin(), seg.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& e : seg) {
      j2.push_back(e.first);
      xi2.push_back(e.second);
    }
  }
  s2[n] = static_cast<int>(j2.size());
  nbr_start.swap(s2);
  nbr_j.swap(j2);
  nbr_xi.swap(xi2);
  make_mirrors();
  // The history lives with the pair's owner (the lower index): move it where ownership changed
  // (xi_ji = -xi_ij exactly).
  for (int i = 0; i < n; ++i)
    for (int k = nbr_start[i]; k < nbr_start[i + 1]; ++k)
      if (nbr_j[k] < i && nbr_xi[k].squaredNorm() > 0.0) {
        nbr_xi[nbr_mirror[k]] = -nbr_xi[k];
        nbr_xi[k].setZero();
      }
  mark_contacts_on();
  std::vector<Vec3> xb(n);
  for (int i = 0; i < n; ++i) xb[new_index[i]] = x_at_build[i];
  x_at_build.swap(xb);
}

void ContactLists::size_near(int n) {
  // Room for every owned entry and every partner entry: a particle's near entries start where
  // its entries start in the full lists (less the ones before it that are not near), so a
  // thread can write those of its particles without knowing how many the others have.
  near.resize(owned.size());
  near_partner_k.resize(partner_k.size());
  near_start.resize(n);
  near_end.resize(n);
  near_partner_start.resize(n);
  near_partner_end.resize(n);
  near_flag.resize(nbr_j.size());
  x_near.resize(n);
}

void ContactLists::build_near_owned(int b, int e, const Vec3* x, const double* r,
                                    const CellGrid* periodic, int own_b, int own_e) {
  // The owned entries whose pair is within the near gap now, or was in contact at the last
  // evaluation. The others are in the open state (no force, no history, not in contact): they
  // were left out of the last near list as well (or were tested then and found apart), and they
  // stay so until the particles have moved by enough to close the gap: testing them would
  // change nothing. The entries of particles [b, e) follow one another from owned_start[b] on;
  // the partner's entry of each pair records whether it is near (for build_near_partners()).
  const int* on = slot_on.data();
  int* flag = near_flag.data();
  OwnedEntry* out = near.data();
  // Within the gap: |d| - r_i - r_j < gap, tested on the squares with a margin of 1e-9 (so that
  // no rounding can leave out a pair within it; a pair kept in excess is tested and found
  // apart, which changes nothing).
  const double widen = 1.0 + 1e-9;
  // A shard leaves out the pairs of two ghosts (nothing it hands back depends on them): those
  // owned by the ghosts before its own particles (the ghosts after them are never tested). They
  // are left out in this one pass, so that the entries of consecutive particles still follow one
  // another: the contact test runs over them in one flat loop (from the first particle's start to
  // the last one's end), and would test again whatever a gap between two particles held.
  int m_out = b < e ? owned_start[b] : 0;
  for (int i = b; i < e; ++i) {
    near_start[i] = m_out;
    const bool ghost_before = i < own_b;
    for (int m = owned_start[i]; m < owned_start[i + 1]; ++m) {
      const OwnedEntry& en = owned[m];
      const Vec3 d = periodic ? periodic->periodic_delta(x[i] - x[en.j]) : Vec3(x[i] - x[en.j]);
      const double reach = (r[i] + r[en.j] + near_gap) * widen;
      const int c = (on[en.k] || d.squaredNorm() < reach * reach) &&
                    !(ghost_before && (en.j < own_b || en.j >= own_e));
      out[m_out] = en;
      m_out += c;
      flag[en.mk] = c;
    }
    near_end[i] = m_out;
  }
}

void ContactLists::build_near_partners(int b, int e, const Vec3* x) {
  // The partners' entries of the near pairs: j's entries of the pairs it does not own (a prefix
  // of its list, in the order of the owners) that the owner found near. Those of particles
  // [b, e) follow one another from partner_start[b] on.
  const int* flag = near_flag.data();
  const int* pk = partner_k.data();
  int* out = near_partner_k.data();
  int a_out = b < e ? partner_start[b] : 0;
  for (int j = b; j < e; ++j) {
    near_partner_start[j] = a_out;
    for (int a = partner_start[j]; a < partner_start[j + 1]; ++a) {
      const int k = pk[a];
      out[a_out] = k;
      a_out += flag[k];
    }
    near_partner_end[j] = a_out;
    x_near[j] = x[j];
  }
}

std::size_t ContactLists::memory_bytes() const {
  return vector_bytes(nbr_start, nbr_j, nbr_xi, nbr_mirror, nbr_own_start, owned_start, owned,
                      slot_fc, slot_m, slot_on, x_at_build, new_start, new_j, new_xi, own_f, own_t,
                      own_c) +
         vector_bytes(near_start, near, near_partner_start, near_partner_k, partner_start,
                      partner_k, x_near);
}

void ContactLists::keep_room() {
  keep_room_after(x_at_build), keep_room_after(x_near);
  keep_room_after(own_f), keep_room_after(own_t), keep_room_after(own_c);
  keep_room_after(nbr_start), keep_room_after(nbr_j), keep_room_after(nbr_xi);
  keep_room_after(nbr_mirror), keep_room_after(nbr_own_start);
  keep_room_after(owned_start), keep_room_after(owned);
  keep_room_after(partner_start), keep_room_after(partner_k);
  keep_room_after(near_start), keep_room_after(near_end), keep_room_after(near);
  keep_room_after(near_partner_start), keep_room_after(near_partner_end);
  keep_room_after(near_partner_k), keep_room_after(near_flag);
  keep_room_after(slot_fc), keep_room_after(slot_m), keep_room_after(slot_on);
}

}  // namespace wetsep
