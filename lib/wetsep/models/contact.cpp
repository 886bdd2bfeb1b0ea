#include "wetsep/models/contact.hpp"

namespace wetsep {

const std::vector<ContactModelInfo>& contact_model_registry() {
  static const std::vector<ContactModelInfo> registry = [] {
    std::vector<ContactModelInfo> r;
    auto add = [&](const char* family) {
      return [&r, family](auto piece) {
        using P = typename decltype(piece)::type;
        r.push_back({family, P::name, P::description});
      };
    };
    for_each_piece(NormalLaws{}, add("normal"));
    for_each_piece(TangentialLaws{}, add("tangential"));
    for_each_piece(RollingLaws{}, add("rolling"));
    return r;
  }();
  return registry;
}

}  // namespace wetsep
