// The per-particle arrays of a particle type, listed once: a particle type P derives from
// ParticleFields<P> and defines `template <class Self, class F> static void fields(Self&, F&)`,
// which calls f(name, array, stored) for each array (stored: whether a checkpoint holds it).
// Compaction, sorting, memory and checkpoints go through for_each_field(), so a new field is
// added in fields() and nowhere else.
#pragma once

#include <type_traits>

namespace wetsep {

template <class P>
struct ParticleFields {
  template <class F>
  void for_each_field(F&& f) {
    P::fields(static_cast<P&>(*this), f);
  }
  template <class F>
  void for_each_field(F&& f) const {
    P::fields(static_cast<const P&>(*this), f);
  }
  // f(name, array, other's array, stored) for each array of this and of `other` together (the
  // same field of two sets of particles, e.g. to copy some of the other's particles).
  template <class F>
  void for_each_field_with(const P& other, F&& f) {
    int k = 0;
    auto outer = [&](const char* name, auto& a, bool stored) {
      int j = 0;
      auto inner = [&](const char*, const auto& b, bool) {
        if constexpr (std::is_same_v<std::decay_t<decltype(a)>, std::decay_t<decltype(b)>>)
          if (j == k) f(name, a, b, stored);
        ++j;
      };
      P::fields(other, inner);
      ++k;
    };
    P::fields(static_cast<P&>(*this), outer);
  }
};

}  // namespace wetsep
