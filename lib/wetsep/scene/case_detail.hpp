// What the two passes of the case-file reader share (case_file.cpp reads, case_validate.cpp
// checks the document against the schema): the helpers of their messages. Internal to scene/
// (it includes toml++, which only this layer may).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#if __has_include(<toml++/toml.hpp>)
#include <toml++/toml.hpp>
#else
#include <toml++/toml.h>
#endif

#include "wetsep/core/error.hpp"
#include "wetsep/scene/schema.hpp"

namespace wetsep::case_detail {

using schema::Key;
using schema::Type;

inline std::string join_path(std::string_view base, std::string_view name) {
  if (base.empty()) return std::string(name);
  std::string s(base);
  s += '.';
  s += name;
  return s;
}

inline std::string list(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
  return s;
}

// "in [run]", "in [solids.class[0].insertion]", "at the top level".
inline std::string in_table(const std::string& kpath) {
  return kpath.empty() ? "at the top level" : "in [" + kpath + "]";
}

// "; did you mean 'end_time'?" when a candidate is close, else "; <what>: a, b, c".
inline std::string suggestion(std::string_view word, const std::vector<std::string>& candidates,
                              std::string_view what) {
  if (auto near = schema::nearest(word, candidates)) return "; did you mean '" + *near + "'?";
  if (candidates.empty()) return "";
  return "; " + std::string(what) + ": " + list(candidates);
}

[[noreturn]] inline void raise(const std::string& file, const toml::source_region& src,
                               const std::string& key, const std::string& message) {
  throw InputError(file, static_cast<int>(src.begin.line), static_cast<int>(src.begin.column), key,
                   message);
}

inline std::string found_type(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "table";
    case toml::node_type::array:
      if (!n.as_array()->empty() && n.as_array()->is_array_of_tables()) return "array of tables";
      return "array of " + std::to_string(n.as_array()->size()) +
             (n.as_array()->size() == 1 ? " element" : " elements");
    case toml::node_type::string:
      return "string";
    case toml::node_type::integer:
      return "integer";
    case toml::node_type::floating_point:
      return "float";
    case toml::node_type::boolean:
      return "bool";
    case toml::node_type::date:
      return "date";
    case toml::node_type::time:
      return "time";
    case toml::node_type::date_time:
      return "date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

inline double number(const toml::node& n) {
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return n.as_floating_point()->get();
}

inline std::string format_value(double v, const Key& k) {
  return schema::format_number(v, k.type == Type::floating);
}

inline std::string axis_name(int a) {
  return a == 0 ? "x" : a == 1 ? "y" : "z";
}

// Pass 1: the whole document against the schema (unknown keys with the nearest valid key
// suggested, types, ranges, allowed values, required keys), in file order; the first problem is
// thrown as an InputError naming the file, line, column and key.
void validate_document(const std::string& file, const toml::table& root);

}  // namespace wetsep::case_detail
