// An X server for VTK's rendering. Debian's VTK renders through GLX only, so a picture needs an X
// display even when nothing is shown: the one in $DISPLAY if it answers, else a private Xvfb.
#pragma once

#include <sys/types.h>

#include <string>

namespace wetsep::render {

// Holds the display the pictures of this process are drawn on. When it started Xvfb, it stops
// it again when destroyed (and the kernel stops it if this process dies first).
class DisplayGuard {
 public:
  DisplayGuard() = default;
  ~DisplayGuard();
  DisplayGuard(DisplayGuard&& other) noexcept;
  DisplayGuard& operator=(DisplayGuard&& other) noexcept;
  DisplayGuard(const DisplayGuard&) = delete;
  DisplayGuard& operator=(const DisplayGuard&) = delete;

  const std::string& name() const { return name_; }  // e.g. ":1"
  bool started_xvfb() const { return pid_ > 0; }
  double startup_seconds() const { return startup_seconds_; }

 private:
  friend DisplayGuard ensure_display(int, int);
  void stop() noexcept;

  std::string name_;
  pid_t pid_ = -1;
  std::string previous_display_;  // $DISPLAY before Xvfb was started ("" if unset)
  bool had_display_ = false;
  double startup_seconds_ = 0.0;
};

// True if an X server answers at `display` (e.g. ":0").
bool display_connectable(const std::string& display);

// Use $DISPLAY if it is set and answers; otherwise start `Xvfb -displayfd ... -screen 0
// WxHx24 -nolisten tcp` on a free display number (at least 1920x1080, and at least
// min_width x min_height) and set $DISPLAY for this process while the guard lives.
// Throws wetsep::Error if there is no X server and Xvfb is not installed or does not start.
DisplayGuard ensure_display(int min_width = 1920, int min_height = 1080);

}  // namespace wetsep::render
