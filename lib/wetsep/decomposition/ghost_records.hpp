// The ghosts' update after a step of a decomposed run: each owner sends one record per particle
// that another rank holds as a ghost, in the order both sides share (the send list of the owner
// for that rank, the receive list of that rank from the owner), so every rank knows the size of
// what it receives and no count is exchanged (Transport::exchange_sized).
#pragma once

#include <cstddef>
#include <vector>

#include "wetsep/decomposition/parts_info.hpp"
#include "wetsep/decomposition/transport.hpp"

namespace wetsep::decomp {

// send[u]: this rank's particles that rank u holds; recv[v]: this rank's ghosts that rank v
// owns. make(i) gives particle i's record, apply(i, record) installs one. out and in are the
// buffers, kept by the caller from step to step (no allocation in the loop of steps). Counts
// the messages, bytes and the update in `traffic`. Collective.
template <class Record, class Make, class Apply>
void exchange_records(Transport& t, const std::vector<std::vector<int>>& send,
                      const std::vector<std::vector<int>>& recv,
                      std::vector<std::vector<char>>& out, std::vector<std::vector<char>>& in,
                      Make&& make, Apply&& apply, Traffic& traffic) {
  const int parts = t.size(), me = t.rank();
  out.resize(parts);
  in.resize(parts);
  for (int u = 0; u < parts; ++u) {
    if (u == me) continue;
    out[u].resize(send[u].size() * sizeof(Record));
    in[u].resize(recv[u].size() * sizeof(Record));
    Record* r = reinterpret_cast<Record*>(out[u].data());
    for (std::size_t k = 0; k < send[u].size(); ++k) r[k] = make(send[u][k]);
    if (!out[u].empty()) {
      ++traffic.messages;
      traffic.bytes += static_cast<long long>(out[u].size());
    }
  }
  ++traffic.updates;
  t.exchange_sized(out, in);
  for (int v = 0; v < parts; ++v) {
    if (v == me) continue;
    const Record* r = reinterpret_cast<const Record*>(in[v].data());
    for (std::size_t k = 0; k < recv[v].size(); ++k) apply(recv[v][k], r[k]);
  }
}

}  // namespace wetsep::decomp
