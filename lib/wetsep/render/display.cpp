// The X display for VTK's rendering: $DISPLAY if it answers, else a private Xvfb started with
// -displayfd (the server picks a free display number and writes it back once it accepts clients).
#include "wetsep/render/display.hpp"

#include <X11/Xlib.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "wetsep/core/error.hpp"

namespace wetsep::render {
namespace {

namespace fs = std::filesystem;

constexpr const char* kNoServer =
    "wetsep render needs an X server; none is set in DISPLAY and Xvfb is not installed: "
    "apt-get install xvfb";

// The first executable `name` in $PATH, or "" if there is none.
std::string find_in_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/" + name;
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
  }
  return {};
}

std::string read_tail(const std::string& path, std::size_t max_chars = 2000) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string s = ss.str();
  if (s.size() > max_chars) s = "..." + s.substr(s.size() - max_chars);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

bool display_connectable(const std::string& display) {
  if (display.empty()) return false;
  ::Display* d = XOpenDisplay(display.c_str());
  if (!d) return false;
  XCloseDisplay(d);
  return true;
}

DisplayGuard::~DisplayGuard() {
  stop();
}

DisplayGuard::DisplayGuard(DisplayGuard&& other) noexcept {
  *this = std::move(other);
}

DisplayGuard& DisplayGuard::operator=(DisplayGuard&& other) noexcept {
  if (this != &other) {
    stop();
    name_ = std::move(other.name_);
    pid_ = other.pid_;
    previous_display_ = std::move(other.previous_display_);
    had_display_ = other.had_display_;
    startup_seconds_ = other.startup_seconds_;
    other.pid_ = -1;
  }
  return *this;
}

void DisplayGuard::stop() noexcept {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  // Give the server two seconds to shut down, then force it.
  for (int i = 0; i < 200; ++i) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_ || (r < 0 && errno == ECHILD)) {
      pid_ = -1;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  if (had_display_) {
    ::setenv("DISPLAY", previous_display_.c_str(), 1);
  } else {
    ::unsetenv("DISPLAY");
  }
}

DisplayGuard ensure_display(int min_width, int min_height) {
  DisplayGuard guard;
  const char* current = std::getenv("DISPLAY");
  if (current && *current && display_connectable(current)) {
    guard.name_ = current;
    return guard;
  }
  const std::string xvfb = find_in_path("Xvfb");
  if (xvfb.empty()) {
    if (current && *current) {
      throw Error(std::string("wetsep render needs an X server; DISPLAY=") + current +
                  " does not answer and Xvfb is not installed: apt-get install xvfb");
    }
    throw Error(kNoServer);
  }

  const auto t0 = std::chrono::steady_clock::now();
  const std::string screen = std::to_string(std::max(1920, min_width)) + "x" +
                             std::to_string(std::max(1080, min_height)) + "x24";
  // The server's messages go to a log file, shown if it fails to start.
  std::string log = (fs::temp_directory_path() / "wetsep_xvfb_XXXXXX").string();
  std::vector<char> log_name(log.begin(), log.end());
  log_name.push_back('\0');
  const int log_fd = ::mkstemp(log_name.data());
  if (log_fd >= 0) log = log_name.data();

  int ready[2] = {-1, -1};
  if (::pipe(ready) != 0) {
    if (log_fd >= 0) {
      ::close(log_fd);
      ::unlink(log.c_str());
    }
    throw Error(std::string("cannot start Xvfb: pipe: ") + std::strerror(errno));
  }
  ::fcntl(ready[0], F_SETFD, FD_CLOEXEC);  // the server keeps only the write end
  const std::string fd_arg = std::to_string(ready[1]);

  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    close_fd(ready[0]);
    close_fd(ready[1]);
    if (log_fd >= 0) {
      ::close(log_fd);
      ::unlink(log.c_str());
    }
    throw Error(std::string("cannot start Xvfb: fork: ") + std::strerror(err));
  }
  if (pid == 0) {
    // Child: the server dies with the thread that started it (even on a crash of wetsep).
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);
    const int null_fd = ::open("/dev/null", O_RDWR);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    const int out_fd = log_fd >= 0 ? log_fd : null_fd;
    if (out_fd >= 0) {
      ::dup2(out_fd, STDOUT_FILENO);
      ::dup2(out_fd, STDERR_FILENO);
    }
    ::setpgid(0, 0);  // not in the terminal's process group: Ctrl-C reaches wetsep only
    // -noreset: otherwise the server resets when its last client disconnects and refuses the
    // clients that connect meanwhile (each VTK window opens its own connection).
    const char* argv[] = {"Xvfb",         "-displayfd", fd_arg.c_str(), "-screen",  "0",
                          screen.c_str(), "-nolisten",  "tcp",          "-noreset", nullptr};
    ::execv(xvfb.c_str(), const_cast<char* const*>(argv));
    ::_exit(127);
  }
  if (log_fd >= 0) ::close(log_fd);
  close_fd(ready[1]);
  guard.pid_ = pid;
  guard.had_display_ = current != nullptr;
  if (current) guard.previous_display_ = current;

  auto fail = [&](const std::string& what) -> Error {
    guard.stop();
    std::string msg = "cannot start Xvfb (" + xvfb + " " + screen + "): " + what;
    const std::string tail = log_fd >= 0 ? read_tail(log) : std::string();
    if (!tail.empty()) msg += "\nXvfb said:\n" + tail;
    if (log_fd >= 0) ::unlink(log.c_str());
    return Error(msg);
  };

  // Read the display number; the server writes it when it accepts connections.
  std::string number;
  const auto deadline = t0 + std::chrono::seconds(20);
  bool done = false;
  while (!done) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      close_fd(ready[0]);
      throw fail("no display number after 20 s");
    }
    pollfd p{ready[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    char buf[32];
    const ssize_t n = ::read(ready[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      close_fd(ready[0]);
      throw fail("the server exited before it was ready");
    }
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] == '\n') {
        done = true;
        break;
      }
      number += buf[i];
    }
  }
  close_fd(ready[0]);
  if (number.empty() || number.find_first_not_of("0123456789") != std::string::npos) {
    throw fail("unexpected display number '" + number + "'");
  }
  guard.name_ = ":" + number;
  ::setenv("DISPLAY", guard.name_.c_str(), 1);
  if (!display_connectable(guard.name_)) {
    throw fail("display " + guard.name_ + " does not accept connections");
  }
  if (log_fd >= 0) ::unlink(log.c_str());
  guard.startup_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return guard;
}

}  // namespace wetsep::render
