// Registries of models as lists of types: each model is a struct that names itself (`name`,
// `description`) and carries its implementation and traits as static members; a registry is the
// list of its structs. What iterates over a list — the table of names the docs and the checks
// read, the dispatch from a case file's name to the compiled code — is generated from it, so a
// new model is one struct and one entry in its list.
#pragma once

#include <string>
#include <vector>

namespace wetsep {

template <class... P>
struct Pieces {};

template <class T>
struct PieceTag {
  using type = T;
};

// f(PieceTag<P>{}) for each piece P of the list, in order.
template <class... P, class F>
void for_each_piece(Pieces<P...>, F&& f) {
  (f(PieceTag<P>{}), ...);
}

// The position in the list of the piece named `name`, or -1.
template <class... P>
int piece_index(Pieces<P...>, const std::string& name) {
  int i = 0, found = -1;
  ((name == P::name ? found = i : 0, ++i), ...);
  return found;
}

// The pieces' names, in the list's order (what a case file may choose).
template <class... P>
std::vector<std::string> piece_names(Pieces<P...>) {
  return {P::name...};
}

// f(PieceTag<P>{}) for the piece at position `index` of the list (nothing when out of range):
// the dispatch from a run-time choice to the code compiled for each piece.
template <class... P, class F>
void with_piece(Pieces<P...>, int index, F&& f) {
  int i = 0;
  ((i++ == index ? (f(PieceTag<P>{}), 0) : 0), ...);
}

}  // namespace wetsep
