// Pictures of a run without a display: snapshots of the VTK series, the classes' mean heights
// over time, partition curves, and the statistics that tell a picture from a blank one. This
// header is plain data; only render.cpp includes VTK. Drawing needs an X server: hold the guard
// of ensure_display() (display.hpp) while calling the functions that write pictures.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "wetsep/core/up.hpp"

namespace wetsep::render {

// Where the camera looks (parallel projection), in the run's case frame (e1, e2, up;
// core/up.hpp): front horizontally along e2 with up up on the screen (e1 to the right), side
// along -e1 (e2 to the right), top along -up (e1 to the right, e2 up), iso from (-e1, -e2, +up).
// With z up (e1, e2 = x, y): front along +y, x to the right, z up (the paper's Fig. 1); with
// y up (x, -z): front along -z, x to the right, y up.
enum class View { front, side, top, iso };
View view_from_string(const std::string& name);  // throws wetsep::InputError
std::string view_name(View view);

struct SnapshotOptions {
  std::vector<double> times;             // simulation times (s); empty: the first and last frame
  std::vector<View> views{View::front};  // one picture per time and view
  std::string output_dir;                // empty: <run dir>/pictures
  int width = 1280, height = 720;        // pixels
  bool fluid = true, walls = true;       // draw these parts when the series has them
  std::string up;                        // "+z", "-y", ...; empty: the run's (run.json), else +z
};

struct Snapshot {
  std::string file;   // the PNG written
  double time = 0.0;  // the frame's time (nearest to the one asked for)
  View view = View::front;
  int solids = 0, fluid_points = 0;  // what was drawn
  double seconds = 0.0;              // reading, drawing and writing this picture
};

// The .pvd collection of a run: `path` is the run's output directory (holding one <case>.pvd)
// or the .pvd itself. Throws wetsep::InputError naming the path if there is none.
std::string find_collection(const std::string& path);

// The up axis of a run: `given` ("+y", "z", ...) if not empty, else run.json's "up" in
// `run_dir`, else +z (a run from before the key, or one still running). A bad name:
// wetsep::InputError.
UpAxis run_up_axis(const std::string& run_dir, const std::string& given = "");

// One PNG per requested time and view: <output_dir>/snapshot_<view>_t<time>.png. Solids as
// shaded spheres of their radius coloured by class (legend from the field data class_names),
// fluid as light-blue translucent points, walls as translucent surfaces with their edges, and
// the time as title. A time outside the series, a missing or unreadable file: wetsep::InputError.
// `on_written` (if set) is called after each picture.
std::vector<Snapshot> render_snapshots(const std::string& run, const SnapshotOptions& options = {},
                                       const std::function<void(const Snapshot&)>& on_written = {});

// File-name form of a time: fixed with at most 4 decimals, trailing zeros dropped ("0.3", "0").
std::string time_label(double time);

struct HeightSeries {
  std::string run_dir;  // holds stats.csv
  std::string label;    // legend prefix; empty: the directory's name
};

struct PlotOptions {
  int width = 1000, height = 700;
  std::string title;  // empty: a default
};

// Mean height (along the run's up axis) of each particle class over time (columns `time` and
// `<class>_mean_z` of each run's stats.csv), all runs in one chart, legend "<label> <class>".
// Returns the number of curves drawn. A missing or malformed stats.csv: wetsep::InputError.
int plot_class_heights(const std::vector<HeightSeries>& runs, const std::string& png_path,
                       const PlotOptions& options = {});

// The products collected by a run's removal zones over time (stats.csv columns fed_mass and
// <sink|float>_product_mass, _purity, _recovery): `quality` false draws the mass fed and the
// mass of each product (g), true their purity and recovery by mass. Returns the curves drawn. A
// run without product zones: wetsep::InputError.
int plot_products(const std::string& run_dir, const std::string& png_path, bool quality,
                  const PlotOptions& options = {});

// Partition (Tromp) curve from a CSV with the columns `density` (kg/m^3) and `sink_fraction`
// (0..1): points and the line through them; rho50 and ep (kg/m^3, NaN: not shown) go into the
// title. Returns the number of points. An unreadable CSV: wetsep::InputError.
int plot_partition_curve(const std::string& csv_path, const std::string& png_path,
                         double rho50 = std::numeric_limits<double>::quiet_NaN(),
                         double ep = std::numeric_limits<double>::quiet_NaN(),
                         const PlotOptions& options = {});

// The partition curve's cut density rho50 and its écart probable Ep over a run (stats.csv columns
// `cut_density` and `ecart_probable`): rho50 and the band rho50 +- Ep (kg/m^3) against time.
// Returns the rows drawn; a table without the columns or without a finite rho50:
// wetsep::InputError.
int plot_cut_history(const std::string& stats_csv, const std::string& png_path,
                     const PlotOptions& options = {});

// One curve of a speed-against-error chart: a validation family's runs at several resolutions.
struct ErrorCurve {
  std::string label;
  std::vector<double> cpu_seconds, error;  // one point per run; error relative (1 = 100 %)
};

// Error against CPU time, both axes logarithmic, one line with markers per curve (points where
// either value is not positive are left out). Returns the curves drawn; none: wetsep::InputError.
int plot_speed_against_error(const std::vector<ErrorCurve>& curves, const std::string& png_path,
                             const PlotOptions& options = {});

struct ImageStatistics {
  int width = 0, height = 0;
  double mean_luminance = 0.0;  // 0..255, Rec. 601 weights
  double std_luminance = 0.0;
  long long colours = 0;  // distinct RGB values
  // Not a picture of anything: uniform (std < 1) or fewer than 10 colours.
  bool blank() const { return std_luminance < 1.0 || colours < 10; }
};

// Reads a PNG (grey, grey-alpha, RGB or RGBA; alpha ignored). Throws wetsep::InputError naming
// the file if it cannot be read.
ImageStatistics image_statistics(const std::string& png_path);

}  // namespace wetsep::render
