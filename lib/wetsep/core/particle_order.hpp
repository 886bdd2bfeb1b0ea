// The order of the particles of a phase: by the cell of their last renumbering (order_cell),
// then by id. A function of the particles themselves, so the particles of pieces of any number
// of ranks go back into the same order.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace wetsep {

// The indices of the particles in their order: perm[k] is the k-th.
template <class Cell>
std::vector<int> particle_order(const std::vector<Cell>& order_cell,
                                const std::vector<std::uint64_t>& id) {
  std::vector<int> perm(id.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int>(i);
  std::sort(perm.begin(), perm.end(), [&](int a, int b) {
    return order_cell[a] != order_cell[b] ? order_cell[a] < order_cell[b] : id[a] < id[b];
  });
  return perm;
}

}  // namespace wetsep
