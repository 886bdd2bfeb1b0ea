// Reading case files (TOML, SI units) into a Scene, and the schema that documents every key.
#pragma once

#include <string>

#include "wetsep/scene/scene.hpp"

namespace wetsep {

// Parse and check a case file. Throws InputError naming file:line:column and key on any
// problem: unknown keys (with the nearest valid key suggested), wrong types, values out of range,
// missing mesh files, references to undefined materials, inconsistent settings.
// Nothing is written by this function. A non-empty `profile` lays the file's
// [profiles.<profile>] table over the rest before reading (an unknown name is an InputError
// listing the profiles the file defines).
Scene load_case(const std::string& path, const std::string& profile = "");

// Same, from text (tests). `path` is used in messages and to resolve relative mesh paths.
Scene load_case_from_string(const std::string& text, const std::string& path,
                            const std::string& profile = "");

// Markdown reference of every key (docs/case_reference.md is this text; a test checks it).
std::string case_reference_markdown();

}  // namespace wetsep
