// Registries of models as lists of types: each model is a struct that names itself (`name`,
// `description`) and carries its implementation and traits as static members; a registry is the
// list of its structs. What iterates over a list — the table of names the docs and the checks
// read, the dispatch from a case file's name to the compiled code — is generated from it, so a
// new model is one struct and one entry in its list.
#pragma once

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

}  // namespace wetsep
