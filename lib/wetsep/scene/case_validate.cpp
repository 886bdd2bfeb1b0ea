// Pass 1 of reading a case file: the document against the schema (see case_file.cpp).
#include <algorithm>
#include <string>
#include <vector>

#include "wetsep/scene/case_detail.hpp"

namespace wetsep::case_detail {

namespace {

// ------------------------------------------------------------------------------------------------
// Pass 1: the document against the schema.

class Validator {
 public:
  explicit Validator(const std::string& file) : file_(file) {}

  void table(const toml::table& t, const std::string& spath, const std::string& kpath) const {
    // Report problems in file order, whatever the order of the keys in toml++'s map.
    std::vector<std::pair<const toml::key*, const toml::node*>> entries;
    for (auto&& [k, v] : t) entries.emplace_back(&k, &v);
    std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
      const auto& pa = a.first->source().begin;
      const auto& pb = b.first->source().begin;
      return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
    });
    for (const auto& [k, v] : entries) {
      const std::string name(k->str());
      const std::string child_kpath = join_path(kpath, name);
      // A quoted key with a dot or brackets ("domain.min") must not match a nested path.
      const Key* spec = name.find_first_of(".[]") == std::string::npos
                            ? schema::find_key(join_path(spath, name))
                            : nullptr;
      if (!spec) {
        std::vector<std::string> names;
        for (const Key* c : schema::children(spath)) names.emplace_back(c->name());
        raise(file_, k->source(), child_kpath,
              "unknown key '" + name + "' " + in_table(kpath) +
                  suggestion(name, names, "valid keys are"));
      }
      value(*v, *spec, child_kpath);
    }
    for (const Key* c : schema::children(spath)) {
      if (!c->required || t.contains(c->name())) continue;
      raise(file_, t.source(), join_path(kpath, c->name()),
            std::string("missing required ") + (c->is_table() ? "table" : "key") + " '" +
                std::string(c->name()) + "' " + in_table(kpath));
    }
  }

 private:
  [[noreturn]] void type_error(const toml::node& n, const Key& spec, const std::string& kpath,
                               const std::string& hint = "") const {
    std::string expected(schema::type_name(spec.type));
    if (spec.type == Type::vec3) expected += " (array of 3 numbers)";
    raise(file_, n.source(), kpath,
          "wrong type: expected " + expected + ", found " + found_type(n) + hint);
  }

  void range(const toml::node& n, double v, const Key& spec, const std::string& kpath) const {
    if (!std::isfinite(v))
      raise(file_, n.source(), kpath, "must be a finite number, got " + format_value(v, spec));
    if (!spec.in_range(v))
      raise(file_, n.source(), kpath,
            "out of range: " + spec.requirement_text() + ", got " + format_value(v, spec));
  }

  void value(const toml::node& n, const Key& spec, const std::string& kpath) const {
    switch (spec.type) {
      case Type::floating:
        if (!n.is_number()) type_error(n, spec, kpath);
        range(n, number(n), spec, kpath);
        return;
      case Type::integer:
        if (!n.is_integer()) type_error(n, spec, kpath);
        range(n, number(n), spec, kpath);
        return;
      case Type::string: {
        if (!n.is_string()) type_error(n, spec, kpath);
        const std::string& s = n.as_string()->get();
        if (!spec.choices.empty() &&
            std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end()) {
          const auto near = schema::nearest(s, spec.choices);
          raise(file_, n.source(), kpath,
                "unknown value '" + s + "'; expected one of: " + list(spec.choices) +
                    (near ? "; did you mean '" + *near + "'?" : ""));
        }
        const bool name_ok = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
          return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '_' || c == '-' || c == '.';
        });
        if ((spec.rule == schema::StringRule::non_empty && s.empty()) ||
            (spec.rule == schema::StringRule::name && !name_ok))
          raise(file_, n.source(), kpath, spec.requirement_text() + ", got '" + s + "'");
        return;
      }
      case Type::boolean:
        if (!n.is_boolean()) type_error(n, spec, kpath);
        return;
      case Type::vec3: {
        const toml::array* a = n.as_array();
        if (!a || a->size() != 3) type_error(n, spec, kpath);
        for (std::size_t i = 0; i < 3; ++i) {
          const toml::node& e = *a->get(i);
          if (!e.is_number())
            raise(file_, e.source(), kpath,
                  "wrong type: expected vec3 (array of 3 numbers), element " +
                      std::to_string(i + 1) + " is a " + found_type(e));
          if (!std::isfinite(number(e)))
            raise(file_, e.source(), kpath,
                  "element " + std::to_string(i + 1) + " is not a finite number");
        }
        return;
      }
      case Type::string_pair: {
        const toml::array* a = n.as_array();
        if (!a || a->size() != 2 || !a->is_homogeneous(toml::node_type::string))
          type_error(n, spec, kpath, a && a->size() == 2 ? " that are not both strings" : "");
        return;
      }
      case Type::table:
        if (!n.is_table())
          type_error(n, spec, kpath,
                     n.is_array() ? "; write [" + spec.path + "], not [[" + spec.path + "]]" : "");
        table(*n.as_table(), spec.path, kpath);
        return;
      case Type::table_array: {
        const toml::array* a = n.as_array();
        if (!a || !(a->empty() || a->is_array_of_tables()))
          type_error(n, spec, kpath,
                     n.is_table() ? "; write each entry as [[" + spec.path + "]]" : "");
        for (std::size_t i = 0; i < a->size(); ++i)
          table(*a->get(i)->as_table(), spec.child_prefix(), kpath + "[" + std::to_string(i) + "]");
        return;
      }
    }
  }

  const std::string& file_;
};

}  // namespace

void validate_document(const std::string& file, const toml::table& root) {
  Validator(file).table(root, "", "");
}

}  // namespace wetsep::case_detail
