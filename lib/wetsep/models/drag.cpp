#include "wetsep/models/drag.hpp"

#include "wetsep/core/error.hpp"

namespace wetsep::coupling {

const std::vector<DragLawInfo>& drag_law_registry() {
  static const std::vector<DragLawInfo> laws = {
      {"di_felice",
       "Di Felice (1994): Dallavalle Cd = (0.63 + 4.8/sqrt(Re))^2, voidage factor eps^(2 - chi), "
       "chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2/2), Re = eps rho d |u - v| / mu",
       &di_felice_drag},
      {"schiller_naumann",
       "Schiller & Naumann (1933): Cd = 24/Re (1 + 0.15 Re^0.687), 0.44 above Re = 1000; an "
       "isolated sphere (no voidage factor)",
       &schiller_naumann_drag},
      {"stokes", "Stokes: F = 3 pi mu d (u - v), no voidage factor; for Re << 1 only",
       &stokes_drag},
  };
  return laws;
}

const DragLawInfo& drag_law(const std::string& name) {
  std::string known;
  for (const auto& l : drag_law_registry()) {
    if (name == l.name) return l;
    known += known.empty() ? l.name : std::string(", ") + l.name;
  }
  throw Error("unknown drag law '" + name + "' (known: " + known + ")");
}

}  // namespace wetsep::coupling
