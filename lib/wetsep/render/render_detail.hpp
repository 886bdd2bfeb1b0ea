// What the snapshots (render.cpp) and the charts (charts.cpp) share: the colours, VTK's error
// messages collected for an exception, and the writing of a picture. Internal to render/.
#pragma once

#include <vtkCommand.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

class vtkRenderWindow;

namespace wetsep::render::detail {

using Colour = std::array<double, 3>;

// Class colours (solids, curves): distinct on white and in grey print.
constexpr std::array<Colour, 10> kPalette{{{0.90, 0.55, 0.10},
                                           {0.15, 0.30, 0.70},
                                           {0.20, 0.62, 0.25},
                                           {0.80, 0.15, 0.15},
                                           {0.55, 0.35, 0.72},
                                           {0.55, 0.38, 0.28},
                                           {0.90, 0.45, 0.72},
                                           {0.45, 0.45, 0.45},
                                           {0.70, 0.70, 0.10},
                                           {0.10, 0.70, 0.78}}};
constexpr Colour kFluid{0.45, 0.70, 0.95};
constexpr Colour kWall{0.55, 0.58, 0.62};
constexpr Colour kEdge{0.15, 0.15, 0.18};
constexpr Colour kText{0.08, 0.08, 0.10};

inline Colour palette(std::size_t i) {
  return kPalette[i % kPalette.size()];
}

// Collects VTK's error messages (instead of printing them) so they can go into an exception.
class ErrorCollector : public vtkCommand {
 public:
  static ErrorCollector* New() { return new ErrorCollector; }
  void Execute(vtkObject*, unsigned long event, void* data) override {
    if (event == vtkCommand::ErrorEvent) {
      errors_ = true;
      if (data) text_ += static_cast<const char*>(data);
    }
  }
  bool errors() const { return errors_; }
  std::string text() const {
    std::string t = text_;
    while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
    return t;
  }
  void clear() {
    errors_ = false;
    text_.clear();
  }

 private:
  bool errors_ = false;
  std::string text_;
};

inline std::string format_fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// The window's picture to a PNG file, written beside it first and renamed (a failed write leaves
// no partial file; wetsep::Error naming the path).
void write_png(vtkRenderWindow* window, const std::string& path);
// The directory, made where missing (wetsep::Error naming it).
void create_output_dir(const std::filesystem::path& dir);
// An output path is given and its directory exists (made where missing).
void check_png_path(const std::string& png_path);

}  // namespace wetsep::render::detail
