// A decomposition of particles into parts: contiguous ranges of an ordering in which neighbours
// are mostly near one another (cell order), one range per part — a thread's shard of the solids
// today; the same ranges, weighted, are what a rank of a run across processes would own.
#pragma once

#include <vector>

namespace wetsep::decomp {

// The parts' ranges: part t owns [split[t], split[t + 1]) of n particles, split[0] = 0 and
// split[parts] = n.
void even_split(std::vector<int>& split, int parts, int n);

// Moves the ranges half way towards equal busy times: busy[t] is the time part t spent on its
// range since the last call (set to zero here). A part keeps at least a tenth of its even share,
// so that its speed stays measured. Ranges that were all idle stay as they are.
void rebalance(std::vector<int>& split, std::vector<double>& busy);

// The part that owns particle g (0 <= g < split.back()).
int owner_of(const std::vector<int>& split, int g);

}  // namespace wetsep::decomp
