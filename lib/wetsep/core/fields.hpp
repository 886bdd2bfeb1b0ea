// The per-particle arrays of a particle type, listed once: a particle type P derives from
// ParticleFields<P> and defines `template <class Self, class F> static void fields(Self&, F&)`,
// which calls f(name, array, use) for each array (use: whether a checkpoint holds it, and the
// name of its array in the frames). Compaction, sorting, memory, checkpoints and the frames' VTK
// arrays go through for_each_field(), so a new field is added in fields() and nowhere else.
#pragma once

#include <type_traits>

namespace wetsep {

// What a field is for besides the particles' state.
struct FieldUse {
  bool stored = true;           // a checkpoint holds it (else it is set again before it is used)
  const char* frame = nullptr;  // the name of its array in the frames, or null (not written)
  // Written to the frames only where the part asks for its optional arrays (the solids' with a
  // coupled fluid, the wall particles' on moving walls).
  bool optional = false;
};
// A field a checkpoint holds, written to the frames as `frame` (null: not written).
constexpr FieldUse stored_field(const char* frame = nullptr) {
  return {true, frame, false};
}
// A field a checkpoint does not hold (set again before it is used).
constexpr FieldUse scratch_field(const char* frame = nullptr, bool optional = false) {
  return {false, frame, optional};
}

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
  // f(name, array, other's array, use) for each array of this and of `other` together (the
  // same field of two sets of particles, e.g. to copy some of the other's particles).
  template <class F>
  void for_each_field_with(const P& other, F&& f) {
    int k = 0;
    auto outer = [&](const char* name, auto& a, FieldUse use) {
      int j = 0;
      auto inner = [&](const char*, const auto& b, FieldUse) {
        if constexpr (std::is_same_v<std::decay_t<decltype(a)>, std::decay_t<decltype(b)>>)
          if (j == k) f(name, a, b, use);
        ++j;
      };
      P::fields(other, inner);
      ++k;
    };
    P::fields(static_cast<P&>(*this), outer);
  }
};

}  // namespace wetsep
