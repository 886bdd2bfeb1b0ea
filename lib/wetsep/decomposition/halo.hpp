// One part's view of a decomposition (partition.hpp): the particles it holds — those it owns and,
// as ghosts, the partners of those that other parts own — and what it exchanges with each other
// part. The partners come from the caller (the DEM's neighbour list, a cell walk of the fluid or
// of the coupling's averaging support), so one mechanism serves every phase; the relation must be
// symmetric (j a partner of i where i is one of j).
//
// The part keeps the whole's order: its particles are sorted by their index in the whole, owned
// and ghosts alike, so a sum over a part's particles runs in the order of the sum over the
// whole. A part sends to part u its owned particles that u holds as ghosts, and receives from u
// its ghosts that u owns, both in the whole's order: message a of u's send list is entry a of
// this part's receive list from u.
#pragma once

#include <cstddef>
#include <vector>

#include "wetsep/decomposition/partition.hpp"

namespace wetsep::decomp {

struct Halo {
  int part = 0;
  std::vector<int> global;             // per particle held: its index in the whole (ascending)
  int owned_begin = 0, owned_end = 0;  // the owned ones: [owned_begin, owned_end) of these
  // Per other part u (the own entry empty): indices (into `global`) of the particles sent to u,
  // and of the ghosts received from u.
  std::vector<std::vector<int>> send, recv;
  // Per particle of the whole: its index here, or -1 (valid after build()).
  std::vector<int> local;

  int size() const { return static_cast<int>(global.size()); }
  int ghosts() const { return size() - (owned_end - owned_begin); }
  std::size_t memory_bytes() const {
    std::size_t b = (global.capacity() + local.capacity()) * sizeof(int);
    for (const auto* lists : {&send, &recv})
      for (const auto& l : *lists) b += l.capacity() * sizeof(int);
    return b;
  }

  // Part `me` of the ranges `split` (partition.hpp); partners(g, visit) calls visit(j) for each
  // partner j of particle g, in any order (duplicates and g itself allowed).
  template <class Partners>
  void build(const std::vector<int>& split, int me, Partners&& partners);
};

// to[l] = from[halo.global[l]]: a field of the whole copied into the part (resized).
template <class Vec>
void gather(const Halo& halo, Vec& to, const Vec& from) {
  to.resize(halo.global.size());
  for (std::size_t l = 0; l < halo.global.size(); ++l) to[l] = from[halo.global[l]];
}

// to[halo.global[l]] = from[l] for the owned particles: a part's field handed back to the whole.
template <class Vec>
void scatter_owned(const Halo& halo, Vec& to, const Vec& from) {
  for (int l = halo.owned_begin; l < halo.owned_end; ++l) to[halo.global[l]] = from[l];
}

// Messages of type T between the parts, one buffer per sending part, receiving part and parity
// of the step: a part that is a step ahead writes the other parity's buffer, so the parts need
// one barrier per step, not two. In a run across processes the same lists name the messages.
template <class T>
class Mailbox {
 public:
  // Buffers for part `halo.part` sending to every other part (its send lists' sizes).
  void size_for(const Halo& halo) {
    for (auto& side : out_) {
      side.resize(halo.send.size());
      for (std::size_t u = 0; u < halo.send.size(); ++u) side[u].resize(halo.send[u].size());
    }
  }
  T* to(int parity, int u) { return out_[parity][u].data(); }
  const T* to(int parity, int u) const { return out_[parity][u].data(); }

 private:
  std::vector<std::vector<T>> out_[2];
};

template <class Partners>
void Halo::build(const std::vector<int>& split, int me, Partners&& partners) {
  const int n = split.back(), parts = static_cast<int>(split.size()) - 1;
  const int ob = split[me], oe = split[me + 1];
  part = me;
  local.assign(n, -1);
  for (int g = ob; g < oe; ++g) {
    local[g] = 0;
    partners(g, [&](int j) { local[j] = 0; });
  }
  global.clear();
  for (int g = 0; g < n; ++g)
    if (local[g] == 0) {
      local[g] = static_cast<int>(global.size());
      global.push_back(g);
    }
  owned_begin = oe > ob ? local[ob] : 0;
  owned_end = owned_begin + (oe - ob);
  send.assign(parts, {});
  recv.assign(parts, {});
  for (int l = 0; l < size(); ++l) {
    const int g = global[l];
    if (l < owned_begin || l >= owned_end) {
      recv[owner_of(split, g)].push_back(l);
      continue;
    }
    partners(g, [&](int j) {
      if (j >= ob && j < oe) return;
      std::vector<int>& s = send[owner_of(split, j)];
      if (s.empty() || s.back() != l) s.push_back(l);
    });
  }
}

}  // namespace wetsep::decomp
