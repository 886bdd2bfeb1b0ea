// The per-particle arrays of a particle type, listed once: a particle type P derives from
// ParticleFields<P> and defines `template <class Self, class F> static void fields(Self&, F&)`,
// which calls f(name, array, stored) for each array (stored: whether a checkpoint holds it).
// Compaction, sorting, memory and checkpoints go through for_each_field(), so a new field is
// added in fields() and nowhere else.
#pragma once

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
};

}  // namespace wetsep
