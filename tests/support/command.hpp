// Running the wetsep command line from a test: its exit code and everything it printed.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace wetsep::test {

struct CommandResult {
  int code;  // exit status; -1 if it did not exit normally
  std::string out;
};

// `prefix` goes before the program (e.g. "env -u DISPLAY"), `args` after it; stderr is merged.
inline CommandResult run_command(const std::string& prefix, const std::string& program,
                                 const std::string& args) {
  const std::string cmd = (prefix.empty() ? "" : prefix + " ") + program + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  if (!p) return {-1, out};
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace wetsep::test
