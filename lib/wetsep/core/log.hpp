// Run log: messages go to a sink chosen by the caller (the command line prints them).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace wetsep {

enum class LogLevel { debug, info, warning };

// A per-simulation logger (no global state). Warnings are also kept for run.json.
class Logger {
 public:
  using Sink = std::function<void(LogLevel, const std::string&)>;
  Logger() = default;
  explicit Logger(Sink sink) : sink_(std::move(sink)) {}
  void set_sink(Sink sink) { sink_ = std::move(sink); }
  void info(const std::string& msg) const {
    if (sink_) sink_(LogLevel::info, msg);
  }
  void debug(const std::string& msg) const {
    if (sink_) sink_(LogLevel::debug, msg);
  }
  void warn(const std::string& msg) {
    warnings_.push_back(msg);
    if (sink_) sink_(LogLevel::warning, msg);
  }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  Sink sink_;
  std::vector<std::string> warnings_;
};

}  // namespace wetsep
