// The case-file reference (docs/case_reference.md) as the schema's text: a section per table,
// a row per key with its type, default, range or allowed values, unit and meaning.
#include <string>
#include <vector>

#include "wetsep/scene/schema.hpp"

namespace wetsep::schema {

namespace {

std::string md_cell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

// The TOML spelling of a table path: "[run]", "[[materials]]", "[solids.class[].insertion]".
std::string table_heading(const Key& k) {
  return k.type == Type::table_array ? "[[" + k.path + "]]" : "[" + k.path + "]";
}

}  // namespace

std::string reference_markdown() {
  std::string md;
  md +=
      "# Case file reference\n"
      "\n"
      "<!-- Generated from lib/wetsep/scene/schema.cpp by case_reference_markdown(); do not edit.\n"
      "     unit_test_scene_case_file checks it; regenerate with\n"
      "     WETSEP_UPDATE_DOCS=1 build/tests/unit_test_scene_case_file -->\n"
      "\n"
      "A case is a TOML file. Rules for every key:\n"
      "\n"
      "- SI units throughout (m, s, kg, Pa, N/m, rad/s); the unit column says which. Two keys are\n"
      "  not SI for convenience and are converted on reading: `walls[].rotate_deg.angle` "
      "(degrees)\n"
      "  and `walls[].motion.rpm` (revolutions per minute). A mesh file may be in other units:\n"
      "  `walls[].scale` or `walls[].units` converts it.\n"
      "- Unknown keys are errors, and the nearest valid key is suggested. So are values of the\n"
      "  wrong type (an integer is accepted where a float is expected, not the other way round),\n"
      "  values out of range, and keys that the chosen options do not use.\n"
      "- Every error names the file, line, column and the dotted key, e.g.\n"
      "  `case.toml:12:1: 'run.end_tme': unknown key 'end_tme' in [run]; did you mean "
      "'end_time'?`.\n"
      "- `vec3` is an array of exactly 3 numbers, `[x, y, z]`.\n"
      "- A table can be written as a `[header]` or inline (`region = { min = [...], max = [...] "
      "}`).\n"
      "  In the paths below, `[]` means \"in each entry of the array of tables\": "
      "`solids.class[].insertion`\n"
      "  is the `insertion` table of each `[[solids.class]]` entry.\n"
      "- Relative paths: `walls[].mesh` is relative to the directory of the case file;\n"
      "  `output.directory` is relative to the working directory wetsep runs in, as in most\n"
      "  simulation codes.\n"
      "- Names (case, materials, classes, walls, removal zones) are letters, digits, `_`, `-` and\n"
      "  `.`, and unique within their kind. Classes and walls refer to materials by name.\n"
      "- The case checksum (FNV-1a 64 of the file's bytes) is recorded with the output.\n"
      "\n"
      "Default `required`: the key must be given; `—`: optional, no value when absent.\n";

  auto row_table = [&](const std::vector<const Key*>& keys) {
    md += "\n| key | type | default | range / values | unit | meaning |\n";
    md += "|---|---|---|---|---|---|\n";
    for (const Key* k : keys) {
      std::string range;
      if (!k->choices.empty()) {
        for (const std::string& c : k->choices) range += (range.empty() ? "`" : ", `") + c + "`";
      } else {
        range = k->range_text();
      }
      md += "| `" + std::string(k->name()) + "` | " + std::string(type_name(k->type)) + " | " +
            md_cell(k->default_text()) + " | " + md_cell(range) + " | " + md_cell(k->unit) + " | " +
            md_cell(k->doc) + " |\n";
    }
  };

  // Each table's section, followed by the sections of the tables inside it.
  auto section = [&](const Key& k, auto&& self) -> void {
    md += "\n## `" + table_heading(k) + "`\n\n";
    md += k.notes.empty() ? k.doc : k.notes;
    md += "\n";
    if (k.required) md += "\nThis table is required.\n";
    const auto keys = children(k.child_prefix());
    if (!keys.empty()) row_table(keys);
    for (const Key* c : keys)
      if (c->is_table()) self(*c, self);
  };
  md += "\n## Top level\n";
  row_table(children(""));
  for (const Key* k : children(""))
    if (k->is_table()) section(*k, section);
  return md;
}

}  // namespace wetsep::schema
