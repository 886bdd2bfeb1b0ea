// The case-file schema in code: one row per key with its type, default, allowed range or values,
// unit and documentation. The reader (case_file.cpp) validates against this table and takes its
// defaults from it, and docs/case_reference.md is generated from it, so they cannot disagree.
//
// Paths are dotted; `[]` stands for "each entry of this array of tables":
//   "run.end_time", "materials[].name", "solids.class[].insertion.region.min".
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace wetsep::schema {

enum class Type {
  floating,     // a number; integers are accepted
  integer,      // an integer (a float is an error)
  string,       // a string
  boolean,      // true / false
  vec3,         // an array of exactly 3 numbers
  string_pair,  // an array of exactly 2 strings
  table,        // a table ([header] or inline { ... })
  table_array,  // an array of tables ([[header]] entries or [ { ... }, ... ])
};

// The name used in messages and docs: "float", "integer", ..., "array of tables".
std::string_view type_name(Type type);

// A default value; std::monostate means "none" (required, or absent has a documented meaning).
using Value =
    std::variant<std::monostate, double, std::int64_t, std::string, bool, std::array<double, 3>>;

// Extra rules for strings.
enum class StringRule {
  any,
  non_empty,
  name,  // non-empty; letters, digits, '_', '-', '.' (names become file names and CSV columns)
};

struct Bound {
  double value = 0.0;
  bool inclusive = true;
};

struct Key {
  std::string path;  // dotted path, "[]" for entries of an array of tables
  Type type = Type::floating;
  bool required = false;
  Value default_value;                // used by the reader when the key is absent
  std::string default_note;           // docs text for contextual defaults ("out/<name>")
  std::optional<Bound> lower, upper;  // numeric range
  std::vector<std::string> choices;   // allowed string values
  StringRule rule = StringRule::any;  // string rule
  std::string unit;                   // SI unit ("" = dimensionless or not a number)
  std::string doc;                    // one line, shown in the parent table's row
  std::string notes;                  // tables only: longer text for the table's section

  std::string_view name() const;    // last component: "end_time"
  std::string_view parent() const;  // "run"; "" for top-level keys
  bool has_default() const { return !std::holds_alternative<std::monostate>(default_value); }
  bool is_table() const { return type == Type::table || type == Type::table_array; }
  // Schema path of the keys inside this table: "run", or "materials[]" for an array of tables.
  std::string child_prefix() const;

  bool in_range(double v) const;
  std::string range_text() const;        // "(0, 1]", ">= 0", "`hertz`, `linear`", ""
  std::string requirement_text() const;  // "must be in (0, 1]", "must be > 0"
  std::string default_text() const;      // "1.0", "[0, 0, -9.81]", "\"lz4\"", "required", ...
};

// Every key, tables before their contents, in documentation order.
const std::vector<Key>& case_schema();

// The key at `path`, or nullptr.
const Key* find_key(std::string_view path);

// The key at `path`; throws std::logic_error if the schema has no such key (a programming error).
const Key& key(std::string_view path);

// Keys directly inside the table whose child prefix is `parent` ("" = top level, "materials[]").
std::vector<const Key*> children(std::string_view parent);

// Levenshtein distance (insertions, deletions, substitutions; case-sensitive).
std::size_t edit_distance(std::string_view a, std::string_view b);

// The candidate nearest to `word` if it is close enough to be a likely typo, else nullopt.
std::optional<std::string> nearest(std::string_view word,
                                   const std::vector<std::string>& candidates);

// Shortest round-trip text of a number, spelled as in TOML ("0.2", "1.0e7", "-9.81"); with
// as_float, integral values keep a ".0" ("1.0"), else not ("1").
std::string format_number(double v, bool as_float = true);

// The Markdown reference (docs/case_reference.md): one section per table.
std::string reference_markdown();

}  // namespace wetsep::schema
