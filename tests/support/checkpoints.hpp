// The first interval checkpoint a run wrote (checkpoint files are named by step, so the
// smallest name is the earliest).
#pragma once

#include <filesystem>
#include <string>

namespace wetsep::test {

inline std::string earliest_checkpoint(const std::filesystem::path& output_dir) {
  std::string first;
  for (const auto& e : std::filesystem::directory_iterator(output_dir / "checkpoints")) {
    const std::string name = e.path().filename().string();
    if (first.empty() || name < std::filesystem::path(first).filename().string())
      first = e.path().string();
  }
  return first;
}

}  // namespace wetsep::test
