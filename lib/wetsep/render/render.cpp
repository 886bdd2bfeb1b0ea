// Pictures with VTK's OpenGL back end: snapshots of a run's series (point sprites shaded as
// spheres, translucent fluid points and walls), charts of the classes' heights and of partition
// curves, and image statistics. With io/, the only translation unit that includes VTK; it draws
// off screen on the X display held by DisplayGuard (display.hpp).
#include "wetsep/render/render.hpp"

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkCommand.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFeatureEdges.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkPointData.h>
#include <vtkPointGaussianMapper.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRect.h>
#include <vtkRegularPolygonSource.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLPolyDataReader.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include "wetsep/core/error.hpp"
#include "wetsep/io/vtk_series.hpp"

namespace wetsep::render {
namespace {

namespace fs = std::filesystem;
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

Colour palette(std::size_t i) {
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

// ---------------------------------------------------------------------------------------------
// The series

struct Frame {
  double time = 0.0;
  std::vector<io::SeriesEntry> parts;
};

std::vector<Frame> frames_of(const std::vector<io::SeriesEntry>& entries) {
  std::map<double, Frame> by_time;
  for (const auto& e : entries) {
    Frame& f = by_time[e.time];
    f.time = e.time;
    f.parts.push_back(e);
  }
  std::vector<Frame> frames;
  frames.reserve(by_time.size());
  for (auto& [t, f] : by_time) frames.push_back(std::move(f));
  return frames;
}

vtkSmartPointer<vtkPolyData> read_part(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw InputError(file.string(), 0, 0, "",
                     "missing VTK file (listed in the run's .pvd collection)");
  }
  vtkNew<ErrorCollector> errors;
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  reader->SetFileName(file.string().c_str());
  reader->Update();
  vtkPolyData* out = reader->GetOutput();
  if (errors->errors() || !out) {
    throw InputError(file.string(), 0, 0, "", "cannot read VTK file: " + errors->text());
  }
  vtkSmartPointer<vtkPolyData> poly = out;
  return poly;
}

std::vector<std::string> class_names_of(vtkPolyData* solids) {
  std::vector<std::string> names;
  vtkFieldData* fd = solids ? solids->GetFieldData() : nullptr;
  auto* s = fd ? vtkStringArray::SafeDownCast(fd->GetAbstractArray("class_names")) : nullptr;
  if (s) {
    for (vtkIdType i = 0; i < s->GetNumberOfValues(); ++i) names.push_back(s->GetValue(i));
  }
  return names;
}

std::string format_fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Decimals that tell neighbouring frames apart (2 to 6).
int title_decimals(const std::vector<Frame>& frames) {
  double spacing = 0.0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const double d = frames[i].time - frames[i - 1].time;
    if (d > 0.0 && (spacing == 0.0 || d < spacing)) spacing = d;
  }
  if (spacing <= 0.0) return 2;
  const int d = static_cast<int>(std::ceil(-std::log10(spacing) - 1e-9));
  return std::clamp(d, 2, 6);
}

// ---------------------------------------------------------------------------------------------
// Snapshots

// Shades a point sprite as a sphere lit from the upper left: discards outside the unit disc,
// takes the normal of the hemisphere facing the camera. `offsetVCVSOutput` is the offset from
// the centre in radii; `diffuseColor` holds the class colour.
constexpr const char* kSphereSplat =
    "//VTK::Color::Impl\n"
    "  float wetsepR2 = dot(offsetVCVSOutput.xy, offsetVCVSOutput.xy);\n"
    "  if (wetsepR2 > 1.0) { discard; }\n"
    "  vec3 wetsepN = vec3(offsetVCVSOutput.xy, sqrt(1.0 - wetsepR2));\n"
    "  vec3 wetsepL = normalize(vec3(-0.4, 0.5, 0.77));\n"
    "  float wetsepDiffuse = max(dot(wetsepN, wetsepL), 0.0);\n"
    "  vec3 wetsepH = normalize(wetsepL + vec3(0.0, 0.0, 1.0));\n"
    "  float wetsepSpec = pow(max(dot(wetsepN, wetsepH), 0.0), 40.0);\n"
    "  ambientColor = diffuseColor * 0.28;\n"
    "  diffuseColor = diffuseColor * (0.72 * wetsepDiffuse) + vec3(0.30 * wetsepSpec);\n";

struct Camera {
  std::array<double, 3> direction, up;
};

Camera camera_of(View view) {
  switch (view) {
    case View::front:
      return {{0, 1, 0}, {0, 0, 1}};
    case View::side:
      return {{-1, 0, 0}, {0, 0, 1}};
    case View::top:
      return {{0, 0, -1}, {0, 1, 0}};
    case View::iso:
      break;
  }
  const double s = 1.0 / std::sqrt(3.0);
  return {{s, s, -s}, {0, 0, 1}};
}

std::array<double, 3> cross(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
std::array<double, 3> normalized(std::array<double, 3> a) {
  const double n = std::sqrt(dot(a, a));
  if (n > 0) {
    for (double& x : a) x /= n;
  }
  return a;
}

struct Bounds {
  std::array<double, 6> b{1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
  bool empty() const { return b[0] > b[1]; }
  void add(const double* o) {
    for (int k = 0; k < 3; ++k) {
      b[2 * k] = std::min(b[2 * k], o[2 * k]);
      b[2 * k + 1] = std::max(b[2 * k + 1], o[2 * k + 1]);
    }
  }
  void add(vtkPolyData* p, double pad = 0.0) {
    if (!p || p->GetNumberOfPoints() == 0) return;
    double o[6];
    p->GetBounds(o);
    for (int k = 0; k < 3; ++k) {
      o[2 * k] -= pad;
      o[2 * k + 1] += pad;
    }
    add(o);
  }
};

// Parallel projection along the view's direction that fits `bounds` with a margin, leaving room
// for the title above.
void place_camera(vtkRenderer* renderer, View view, const Bounds& bounds, double aspect) {
  const Camera c = camera_of(view);
  const auto d = normalized(c.direction);
  const auto right = normalized(cross(d, c.up));
  const auto up = normalized(cross(right, d));
  const auto& b = bounds.b;
  const std::array<double, 3> centre{(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2};
  double w = 0, h = 0, depth = 0;
  for (int i = 0; i < 8; ++i) {
    const std::array<double, 3> p{b[i & 1], b[2 + ((i >> 1) & 1)], b[4 + ((i >> 2) & 1)]};
    const std::array<double, 3> r{p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
    w = std::max(w, std::abs(dot(r, right)));
    h = std::max(h, std::abs(dot(r, up)));
    depth = std::max(depth, std::abs(dot(r, d)));
  }
  double scale = std::max(h, w / aspect) * 1.14;  // half height of the view
  if (scale <= 0.0) scale = 1.0;
  // Shift the picture down a little: the title sits above the scene.
  const double shift = 0.06 * scale;
  const double dist = std::max(1.0, 4.0 * (depth + std::max(w, h)));
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->ParallelProjectionOn();
  cam->SetFocalPoint(centre[0] + shift * up[0], centre[1] + shift * up[1],
                     centre[2] + shift * up[2]);
  cam->SetPosition(centre[0] + shift * up[0] - dist * d[0], centre[1] + shift * up[1] - dist * d[1],
                   centre[2] + shift * up[2] - dist * d[2]);
  cam->SetViewUp(up[0], up[1], up[2]);
  cam->SetParallelScale(scale);
  renderer->ResetCameraClippingRange(b[0], b[1], b[2], b[3], b[4], b[5]);
}

void write_png(vtkRenderWindow* window, const std::string& path) {
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  const fs::path target(path);
  const fs::path tmp = target.parent_path() / (target.filename().string() + ".tmp.png");
  vtkNew<ErrorCollector> errors;
  vtkNew<vtkPNGWriter> writer;
  writer->AddObserver(vtkCommand::ErrorEvent, errors);
  writer->SetFileName(tmp.string().c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  std::error_code ec;
  if (errors->errors() || writer->GetErrorCode() != 0 || !fs::is_regular_file(tmp, ec)) {
    fs::remove(tmp, ec);
    throw Error("cannot write the picture '" + path + "': " + errors->text());
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error("cannot write the picture '" + path + "': " + ec.message());
  }
}

void create_output_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    throw Error("cannot create the picture directory '" + dir.string() + "': " + ec.message());
  }
}

vtkSmartPointer<vtkRenderWindow> offscreen_window(int width, int height) {
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(width, height);
  return window;
}

struct FrameData {
  vtkSmartPointer<vtkPolyData> solids, fluid;
  std::vector<vtkSmartPointer<vtkPolyData>> walls;
};

FrameData read_frame(const fs::path& base, const Frame& frame, const SnapshotOptions& options) {
  FrameData data;
  for (const auto& part : frame.parts) {
    const fs::path file = base / part.file;
    if (part.part == "solids") {
      data.solids = read_part(file);
    } else if (part.part == "fluid") {
      if (options.fluid) data.fluid = read_part(file);
    } else if (part.part.rfind("wall", 0) == 0) {
      if (options.walls) data.walls.push_back(read_part(file));
    }
  }
  return data;
}

// Draws one frame in one view into `window` (one renderer, rebuilt each time).
void draw_frame(vtkRenderWindow* window, const FrameData& data, View view, const std::string& title,
                int width, int height) {
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(1.0, 1.0, 1.0);
  renderer->UseDepthPeelingOff();
  const double font_scale = height / 720.0;

  Bounds bounds;
  for (const auto& w : data.walls) bounds.add(w);

  // Walls: translucent surface and the feature edges (the container's outline).
  for (const auto& w : data.walls) {
    if (w->GetNumberOfPolys() == 0) continue;
    vtkNew<vtkPolyDataMapper> surface_mapper;
    surface_mapper->SetInputData(w);
    surface_mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> surface;
    surface->SetMapper(surface_mapper);
    surface->GetProperty()->SetColor(kWall[0], kWall[1], kWall[2]);
    surface->GetProperty()->SetOpacity(0.12);
    renderer->AddActor(surface);

    vtkNew<vtkFeatureEdges> edges;
    edges->SetInputData(w);
    edges->BoundaryEdgesOn();
    edges->FeatureEdgesOn();
    edges->SetFeatureAngle(30.0);
    edges->NonManifoldEdgesOff();
    edges->ManifoldEdgesOff();
    edges->ColoringOff();
    vtkNew<vtkPolyDataMapper> edge_mapper;
    edge_mapper->SetInputConnection(edges->GetOutputPort());
    edge_mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> edge_actor;
    edge_actor->SetMapper(edge_mapper);
    edge_actor->GetProperty()->SetColor(kEdge[0], kEdge[1], kEdge[2]);
    edge_actor->GetProperty()->SetLineWidth(static_cast<float>(std::max(1.0, 2.0 * font_scale)));
    edge_actor->GetProperty()->LightingOff();
    renderer->AddActor(edge_actor);
  }

  // Solids: sprites of their radius, shaded as spheres, coloured by class.
  std::vector<std::string> names = class_names_of(data.solids);
  if (data.solids && data.solids->GetNumberOfPoints() > 0) {
    vtkPolyData* s = data.solids;
    double max_radius = 0.0;
    if (vtkDataArray* r = s->GetPointData()->GetArray("radius")) max_radius = r->GetRange()[1];
    bounds.add(s, max_radius);
    int classes = static_cast<int>(names.size());
    vtkDataArray* cls = s->GetPointData()->GetArray("class");
    if (cls) classes = std::max(classes, static_cast<int>(cls->GetRange()[1]) + 1);
    classes = std::max(classes, 1);
    while (static_cast<int>(names.size()) < classes) {
      names.push_back("class " + std::to_string(names.size()));
    }
    vtkNew<vtkLookupTable> lut;
    lut->SetNumberOfTableValues(classes);
    lut->SetTableRange(-0.5, classes - 0.5);
    for (int i = 0; i < classes; ++i) {
      const Colour c = palette(static_cast<std::size_t>(i));
      lut->SetTableValue(i, c[0], c[1], c[2], 1.0);
    }
    lut->Build();

    vtkNew<vtkPointGaussianMapper> mapper;
    mapper->SetInputData(s);
    mapper->SetScaleArray(s->GetPointData()->GetArray("radius") ? "radius" : nullptr);
    mapper->SetScaleFactor(s->GetPointData()->GetArray("radius") ? 1.0 : 0.002);
    mapper->SetSplatShaderCode(kSphereSplat);
    mapper->SetTriangleScale(1.0f);
    mapper->EmissiveOff();
    if (cls) {
      mapper->SetLookupTable(lut);
      mapper->UseLookupTableScalarRangeOn();
      mapper->SetScalarModeToUsePointFieldData();
      mapper->SelectColorArray("class");
      mapper->ScalarVisibilityOn();
    } else {
      mapper->ScalarVisibilityOff();
    }
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    const Colour c0 = palette(0);
    actor->GetProperty()->SetColor(c0[0], c0[1], c0[2]);
    renderer->AddActor(actor);

    // Legend: one disc per class in its colour, with the class name.
    vtkNew<vtkRegularPolygonSource> disc;
    disc->SetNumberOfSides(24);
    disc->SetRadius(0.5);
    disc->GeneratePolygonOn();
    disc->GeneratePolylineOff();
    disc->Update();
    vtkNew<vtkLegendBoxActor> legend;
    legend->SetNumberOfEntries(classes);
    for (int i = 0; i < classes; ++i) {
      Colour c = palette(static_cast<std::size_t>(i));
      legend->SetEntry(i, disc->GetOutput(), names[static_cast<std::size_t>(i)].c_str(), c.data());
    }
    legend->BorderOff();
    legend->SetPadding(4);
    legend->GetEntryTextProperty()->SetColor(kText[0], kText[1], kText[2]);
    legend->GetEntryTextProperty()->SetFontSize(static_cast<int>(18 * font_scale));
    legend->GetEntryTextProperty()->ShadowOff();
    legend->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    legend->GetPositionCoordinate()->SetValue(0.84, 0.96 - 0.05 * classes);
    legend->GetPosition2Coordinate()->SetCoordinateSystemToNormalizedViewport();
    legend->GetPosition2Coordinate()->SetValue(0.15, 0.05 * classes);
    renderer->AddActor2D(legend);
  }

  // Fluid: small light-blue points, translucent.
  if (data.fluid && data.fluid->GetNumberOfPoints() > 0) {
    bounds.add(data.fluid);
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(data.fluid);
    mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->GetProperty()->SetRepresentationToPoints();
    actor->GetProperty()->SetPointSize(static_cast<float>(std::max(1.0, 2.0 * font_scale)));
    actor->GetProperty()->SetColor(kFluid[0], kFluid[1], kFluid[2]);
    actor->GetProperty()->SetOpacity(0.3);
    actor->GetProperty()->LightingOff();
    renderer->AddActor(actor);
  }

  vtkNew<vtkTextActor> text;
  text->SetInput(title.c_str());
  text->GetTextProperty()->SetFontSize(static_cast<int>(26 * font_scale));
  text->GetTextProperty()->SetColor(kText[0], kText[1], kText[2]);
  text->GetTextProperty()->SetJustificationToCentered();
  text->GetTextProperty()->SetVerticalJustificationToTop();
  text->GetTextProperty()->BoldOn();
  text->GetTextProperty()->ShadowOff();
  text->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  text->GetPositionCoordinate()->SetValue(0.5, 0.975);
  renderer->AddActor2D(text);

  if (bounds.empty()) {
    const double unit[6] = {0, 1, 0, 1, 0, 1};
    bounds.add(unit);
  }
  place_camera(renderer, view, bounds, static_cast<double>(width) / height);

  window->GetRenderers()->RemoveAllItems();
  window->AddRenderer(renderer);
  window->Render();
}

// ---------------------------------------------------------------------------------------------
// CSV tables (stats.csv, partition curves)

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // NaN for empty or "nan" cells and unread columns
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (columns[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
};

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n\"");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t\r\n\"");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

// Reads a CSV with a header row; '#' lines are comments. Every data row must have the header's
// number of cells; the columns `numeric` accepts must hold numbers (empty or "nan" read as NaN),
// the others are not read.
CsvTable read_csv(const std::string& path, const std::function<bool(const std::string&)>& numeric) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path, 0, 0, "", "no such file");
  std::ifstream f(path);
  if (!f) throw InputError(path, 0, 0, "", "cannot open the file");
  CsvTable t;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    const std::string stripped = trim(line);
    if (stripped.empty() || stripped[0] == '#') continue;
    std::vector<std::string> cells = split(line);
    if (t.columns.empty()) {
      t.columns = std::move(cells);
      continue;
    }
    if (cells.size() != t.columns.size()) {
      throw InputError(path, line_no, 0, "",
                       std::to_string(cells.size()) + " cells, the header has " +
                           std::to_string(t.columns.size()));
    }
    std::vector<double> row(cells.size(), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string& c = cells[i];
      if (c.empty() || !numeric(t.columns[i])) continue;
      char* end = nullptr;
      row[i] = std::strtod(c.c_str(), &end);
      if (end == c.c_str() || *end != '\0') {
        throw InputError(path, line_no, static_cast<int>(i + 1), t.columns[i],
                         "not a number: '" + c + "'");
      }
    }
    t.rows.push_back(std::move(row));
  }
  if (t.columns.empty()) throw InputError(path, 0, 0, "", "empty file (no header row)");
  return t;
}

// A chart in an off-screen context view, written to a PNG.
struct ChartWindow {
  vtkNew<vtkContextView> view;
  vtkNew<vtkChartXY> chart;
  ChartWindow(int width, int height, const std::string& title) {
    view->GetRenderWindow()->SetOffScreenRendering(1);
    view->GetRenderWindow()->SetMultiSamples(0);
    view->GetRenderWindow()->SetSize(width, height);
    view->GetRenderer()->SetBackground(1.0, 1.0, 1.0);
    view->GetScene()->AddItem(chart);
    // Leave a band above the plot for the title (the chart draws it just above its plot area).
    chart->SetAutoSize(false);
    chart->SetSize(
        vtkRectf(0.0f, 0.0f, static_cast<float>(width), static_cast<float>(height - 36)));
    chart->SetTitle(title);
    chart->GetTitleProperties()->SetFontSize(20);
    chart->GetTitleProperties()->BoldOn();
    chart->GetTitleProperties()->SetColor(kText[0], kText[1], kText[2]);
  }
  void axis_titles(const std::string& x, const std::string& y) {
    for (auto [axis, name] : {std::pair{vtkAxis::BOTTOM, x}, std::pair{vtkAxis::LEFT, y}}) {
      vtkAxis* a = chart->GetAxis(axis);
      a->SetTitle(name);
      a->GetTitleProperties()->SetFontSize(16);
      a->GetTitleProperties()->BoldOff();
      a->GetLabelProperties()->SetFontSize(14);
    }
  }
  // The legend in the plot's top corner, left or right (vtkChartLegend::LEFT / RIGHT).
  void legend(int horizontal) {
    chart->SetShowLegend(true);
    chart->GetLegend()->SetHorizontalAlignment(horizontal);
    chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);
    chart->GetLegend()->GetLabelProperties()->SetFontSize(14);
  }
  void write(const std::string& path) {
    view->GetRenderWindow()->Render();
    write_png(view->GetRenderWindow(), path);
  }
};

void check_png_path(const std::string& png_path) {
  if (png_path.empty()) throw InputError("", 0, 0, "-o", "no output file given");
  const fs::path parent = fs::path(png_path).parent_path();
  if (!parent.empty()) create_output_dir(parent);
}

}  // namespace

// -----------------------------------------------------------------------------------------------

View view_from_string(const std::string& name) {
  if (name == "front") return View::front;
  if (name == "side") return View::side;
  if (name == "top") return View::top;
  if (name == "iso") return View::iso;
  throw InputError(name, 0, 0, "--view", "unknown view; expected front, side, top or iso");
}

std::string view_name(View view) {
  switch (view) {
    case View::front:
      return "front";
    case View::side:
      return "side";
    case View::top:
      return "top";
    case View::iso:
      return "iso";
  }
  return "front";
}

std::string time_label(double time) {
  std::string s = format_fixed(time, 4);
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  return s;
}

std::string find_collection(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  if (!fs::exists(p, ec)) throw InputError(path, 0, 0, "", "no such run directory");
  if (fs::is_regular_file(p, ec)) {
    if (p.extension() != ".pvd") {
      throw InputError(path, 0, 0, "", "not a run directory or a .pvd collection");
    }
    return path;
  }
  if (!fs::is_directory(p, ec)) throw InputError(path, 0, 0, "", "not a run directory");
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(p, ec)) {
    if (e.is_regular_file(ec) && e.path().extension() == ".pvd") found.push_back(e.path());
  }
  if (found.empty()) {
    throw InputError(path, 0, 0, "",
                     "no .pvd collection in this directory (a run's output holds <case>.pvd)");
  }
  if (found.size() > 1) {
    std::sort(found.begin(), found.end());
    std::string list;
    for (const auto& f : found) list += (list.empty() ? "" : ", ") + f.filename().string();
    throw InputError(path, 0, 0, "", "several .pvd collections (" + list + "); name one");
  }
  return found.front().string();
}

std::vector<Snapshot> render_snapshots(const std::string& run, const SnapshotOptions& options,
                                       const std::function<void(const Snapshot&)>& on_written) {
  if (options.width < 16 || options.height < 16 || options.width > 8192 || options.height > 8192) {
    throw InputError(std::to_string(options.width) + "x" + std::to_string(options.height), 0, 0,
                     "--size", "picture size out of range (16 to 8192 pixels a side)");
  }
  const std::string pvd = find_collection(run);
  std::vector<io::SeriesEntry> entries;
  try {
    entries = io::read_pvd(pvd);
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(pvd, 0, 0, "", std::string("unreadable collection: ") + e.what());
  }
  const std::vector<Frame> frames = frames_of(entries);
  if (frames.empty()) throw InputError(pvd, 0, 0, "", "the collection lists no frames");

  // The frames asked for: nearest to each time, within half a frame spacing of the series.
  double half_spacing = 1e-9;
  if (frames.size() > 1) {
    half_spacing =
        0.5 * (frames.back().time - frames.front().time) / static_cast<double>(frames.size() - 1);
  }
  std::vector<const Frame*> chosen;
  if (options.times.empty()) {
    chosen.push_back(&frames.front());
    if (frames.size() > 1) chosen.push_back(&frames.back());
  }
  for (double t : options.times) {
    if (!std::isfinite(t) || t < frames.front().time - half_spacing ||
        t > frames.back().time + half_spacing) {
      throw InputError(pvd, 0, 0, "--time",
                       "time " + time_label(t) + " s is outside the series (" +
                           time_label(frames.front().time) + " to " +
                           time_label(frames.back().time) + " s)");
    }
    const Frame* best = &frames.front();
    for (const Frame& f : frames) {
      if (std::abs(f.time - t) < std::abs(best->time - t)) best = &f;
    }
    chosen.push_back(best);
  }

  const fs::path base = fs::path(pvd).parent_path();
  fs::path out_dir(options.output_dir);
  if (out_dir.empty()) out_dir = base / "pictures";  // the run directory holds the .pvd
  const int decimals = title_decimals(frames);
  const std::vector<View> views =
      options.views.empty() ? std::vector<View>{View::front} : options.views;
  const std::string case_name = fs::path(pvd).stem().string();

  create_output_dir(out_dir);
  vtkSmartPointer<vtkRenderWindow> window = offscreen_window(options.width, options.height);
  std::vector<Snapshot> done;
  std::vector<std::pair<const Frame*, View>> drawn;  // each picture once
  for (const Frame* frame : chosen) {
    for (View view : views) {
      if (std::find(drawn.begin(), drawn.end(), std::pair{frame, view}) != drawn.end()) continue;
      drawn.emplace_back(frame, view);
      const auto t0 = std::chrono::steady_clock::now();
      const FrameData data = read_frame(base, *frame, options);
      const std::string title = case_name + "    t = " + format_fixed(frame->time, decimals) + " s";
      draw_frame(window, data, view, title, options.width, options.height);
      Snapshot s;
      s.time = frame->time;
      s.view = view;
      s.file = (out_dir / ("snapshot_" + view_name(view) + "_t" + time_label(frame->time) + ".png"))
                   .string();
      write_png(window, s.file);
      s.solids = data.solids ? static_cast<int>(data.solids->GetNumberOfPoints()) : 0;
      s.fluid_points = data.fluid ? static_cast<int>(data.fluid->GetNumberOfPoints()) : 0;
      s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (on_written) on_written(s);
      done.push_back(std::move(s));
    }
  }
  return done;
}

int plot_products(const std::string& run_dir, const std::string& png_path, bool quality,
                  const PlotOptions& options) {
  check_png_path(png_path);
  const std::string csv = (fs::path(run_dir) / "stats.csv").string();
  const std::vector<std::string> wanted =
      quality ? std::vector<std::string>{"sink_product_purity", "sink_product_recovery",
                                         "float_product_purity", "float_product_recovery"}
              : std::vector<std::string>{"fed_mass", "sink_product_mass", "float_product_mass"};
  const CsvTable table = read_csv(csv, [&](const std::string& name) {
    return name == "time" || std::find(wanted.begin(), wanted.end(), name) != wanted.end();
  });
  const int time_col = table.column("time");
  if (time_col < 0) throw InputError(csv, 1, 0, "", "no 'time' column");
  if (table.column(wanted.front()) < 0)
    throw InputError(csv, 1, 0, "",
                     "no product columns: the case has no [[removal]] zone with a product");
  ChartWindow cw(options.width, options.height,
                 options.title.empty()
                     ? (quality ? "Purity and recovery of the products" : "Mass of the products")
                     : options.title);
  cw.axis_titles("time (s)", quality ? "fraction (by mass)" : "mass (g)");
  const double scale = quality ? 1.0 : 1000.0;
  int drawn = 0;
  for (std::size_t k = 0; k < wanted.size(); ++k) {
    const int c = table.column(wanted[k]);
    if (c < 0) continue;
    auto t = vtkSmartPointer<vtkTable>::New();
    vtkNew<vtkDoubleArray> x, y;
    x->SetName("time");
    std::string label = wanted[k];
    std::replace(label.begin(), label.end(), '_', ' ');
    y->SetName(label.c_str());
    for (const auto& row : table.rows) {
      const double tv = row[static_cast<std::size_t>(time_col)];
      const double v = row[static_cast<std::size_t>(c)];
      if (std::isfinite(tv) && std::isfinite(v)) {
        x->InsertNextValue(tv);
        y->InsertNextValue(scale * v);
      }
    }
    if (x->GetNumberOfTuples() == 0) continue;
    t->AddColumn(x);
    t->AddColumn(y);
    vtkPlot* line = cw.chart->AddPlot(vtkChart::LINE);
    line->SetInputData(t, 0, 1);
    // Sink blue-ish, float orange-ish (the class palette), fed grey; recovery dashed.
    const bool sink = wanted[k].rfind("sink", 0) == 0, fed = wanted[k] == "fed_mass";
    const Colour col = fed ? Colour{0.4, 0.4, 0.4} : palette(sink ? 1 : 0);
    line->SetColor(static_cast<unsigned char>(255 * col[0]),
                   static_cast<unsigned char>(255 * col[1]),
                   static_cast<unsigned char>(255 * col[2]), 255);
    line->SetWidth(2.5f);
    if (wanted[k].find("recovery") != std::string::npos || fed)
      line->GetPen()->SetLineType(vtkPen::DASH_LINE);
    line->SetLabel(label);
    ++drawn;
  }
  if (drawn == 0) throw InputError(csv, 0, 0, "", "no rows with product values to plot");
  cw.legend(vtkChartLegend::LEFT);
  cw.write(png_path);
  return drawn;
}

int plot_class_heights(const std::vector<HeightSeries>& runs, const std::string& png_path,
                       const PlotOptions& options) {
  if (runs.empty()) throw InputError("", 0, 0, "", "no run directory given");
  check_png_path(png_path);

  struct Curve {
    std::string name;
    std::size_t class_index, run_index;
    vtkSmartPointer<vtkTable> table;
  };
  std::vector<Curve> curves;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const fs::path dir(runs[r].run_dir);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      throw InputError(runs[r].run_dir, 0, 0, "", "no such run directory");
    }
    const std::string csv = (dir / "stats.csv").string();
    const std::string suffix = "_mean_z";
    const CsvTable table = read_csv(csv, [&](const std::string& name) {
      return name == "time" ||
             (name.size() > suffix.size() &&
              name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0);
    });
    const int time_col = table.column("time");
    if (time_col < 0) throw InputError(csv, 1, 0, "", "no 'time' column");
    std::string label = runs[r].label;
    if (label.empty()) {
      fs::path norm = dir.lexically_normal();
      if (norm.filename().empty()) norm = norm.parent_path();  // "run/" -> "run"
      label = norm.filename().string();
    }
    std::size_t class_index = 0;
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      const std::string& name = table.columns[c];
      if (name.size() <= suffix.size() ||
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
        continue;
      }
      const std::string cls = name.substr(0, name.size() - suffix.size());
      auto t = vtkSmartPointer<vtkTable>::New();
      vtkNew<vtkDoubleArray> x, y;
      x->SetName("time");
      y->SetName((label + " " + cls).c_str());
      for (const auto& row : table.rows) {
        const double tv = row[static_cast<std::size_t>(time_col)], zv = row[c];
        if (std::isfinite(tv) && std::isfinite(zv)) {
          x->InsertNextValue(tv);
          y->InsertNextValue(zv);
        }
      }
      t->AddColumn(x);
      t->AddColumn(y);
      curves.push_back({label + " " + cls, class_index++, r, t});
    }
    if (class_index == 0) {
      throw InputError(csv, 1, 0, "", "no '<class>_mean_z' column (a run without solids?)");
    }
  }

  ChartWindow cw(options.width, options.height,
                 options.title.empty() ? "Mean height of each particle class" : options.title);
  cw.axis_titles("time (s)", "mean height z (m)");
  const int styles[] = {vtkPen::SOLID_LINE, vtkPen::DASH_LINE, vtkPen::DOT_LINE,
                        vtkPen::DASH_DOT_LINE, vtkPen::DASH_DOT_DOT_LINE};
  int drawn = 0;
  for (const Curve& c : curves) {
    if (c.table->GetNumberOfRows() == 0) continue;
    vtkPlot* line = cw.chart->AddPlot(vtkChart::LINE);
    line->SetInputData(c.table, 0, 1);
    // Colour per class, line style per run (the paper's Fig. 2 layout).
    const Colour col = palette(c.class_index);
    line->SetColor(static_cast<unsigned char>(255 * col[0]),
                   static_cast<unsigned char>(255 * col[1]),
                   static_cast<unsigned char>(255 * col[2]), 255);
    line->SetWidth(2.5f);
    line->GetPen()->SetLineType(styles[c.run_index % std::size(styles)]);
    line->SetLabel(c.name);
    ++drawn;
  }
  if (drawn == 0) {
    throw InputError(runs.front().run_dir + "/stats.csv", 0, 0, "",
                     "no rows with a class's mean height to plot");
  }
  cw.legend(vtkChartLegend::RIGHT);
  cw.write(png_path);
  return drawn;
}

int plot_partition_curve(const std::string& csv_path, const std::string& png_path, double rho50,
                         double ep, const PlotOptions& options) {
  check_png_path(png_path);
  const CsvTable table = read_csv(csv_path, [](const std::string& name) {
    return name == "density" || name == "sink_fraction";
  });
  const int dc = table.column("density"), sc = table.column("sink_fraction");
  if (dc < 0 || sc < 0) {
    throw InputError(csv_path, 1, 0, "", "needs the columns 'density' and 'sink_fraction'");
  }
  std::vector<std::pair<double, double>> points;
  for (const auto& row : table.rows) {
    const double d = row[static_cast<std::size_t>(dc)], s = row[static_cast<std::size_t>(sc)];
    if (std::isfinite(d) && std::isfinite(s)) points.emplace_back(d, s);
  }
  if (points.empty()) throw InputError(csv_path, 0, 0, "", "no data rows");
  std::sort(points.begin(), points.end());

  vtkNew<vtkTable> t;
  vtkNew<vtkDoubleArray> x, y;
  x->SetName("density");
  y->SetName("sink fraction");
  for (const auto& [d, s] : points) {
    x->InsertNextValue(d);
    y->InsertNextValue(s);
  }
  t->AddColumn(x);
  t->AddColumn(y);

  std::string title = options.title.empty() ? "Partition curve" : options.title;
  if (std::isfinite(rho50)) title += "    rho50 = " + format_fixed(rho50, 1) + " kg/m\xC2\xB3";
  if (std::isfinite(ep)) title += "    Ep = " + format_fixed(ep, 1) + " kg/m\xC2\xB3";
  ChartWindow cw(options.width, options.height, title);
  cw.axis_titles("density (kg/m\xC2\xB3)", "fraction to sink");
  vtkAxis* yaxis = cw.chart->GetAxis(vtkAxis::LEFT);
  yaxis->SetBehavior(vtkAxis::FIXED);
  yaxis->SetRange(-0.02, 1.02);
  const double span = std::max(points.back().first - points.front().first, 1.0);
  vtkAxis* xaxis = cw.chart->GetAxis(vtkAxis::BOTTOM);
  xaxis->SetBehavior(vtkAxis::FIXED);
  xaxis->SetRange(points.front().first - 0.03 * span, points.back().first + 0.03 * span);
  const Colour c = palette(1);
  const auto uc = [](double v) { return static_cast<unsigned char>(255 * v); };
  vtkPlot* line = cw.chart->AddPlot(vtkChart::LINE);
  line->SetInputData(t, 0, 1);
  line->SetColor(uc(c[0]), uc(c[1]), uc(c[2]), 255);
  line->SetWidth(2.0f);
  auto* dots = vtkPlotPoints::SafeDownCast(cw.chart->AddPlot(vtkChart::POINTS));
  dots->SetInputData(t, 0, 1);
  dots->SetColor(uc(palette(3)[0]), uc(palette(3)[1]), uc(palette(3)[2]), 255);
  dots->SetMarkerStyle(vtkPlotPoints::CIRCLE);
  dots->SetMarkerSize(10.0f);
  cw.chart->SetShowLegend(false);
  cw.write(png_path);
  return static_cast<int>(points.size());
}

int plot_speed_against_error(const std::vector<ErrorCurve>& curves, const std::string& png_path,
                             const PlotOptions& options) {
  check_png_path(png_path);
  ChartWindow cw(options.width, options.height,
                 options.title.empty() ? "Error against CPU time" : options.title);
  cw.axis_titles("CPU time (s)", "relative error");
  const auto uc = [](double v) { return static_cast<unsigned char>(255 * v); };
  const int markers[] = {vtkPlotPoints::CIRCLE, vtkPlotPoints::SQUARE, vtkPlotPoints::DIAMOND,
                         vtkPlotPoints::CROSS, vtkPlotPoints::PLUS};
  int drawn = 0;
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const ErrorCurve& c = curves[i];
    std::vector<std::pair<double, double>> pts;
    for (std::size_t k = 0; k < std::min(c.cpu_seconds.size(), c.error.size()); ++k)
      if (c.cpu_seconds[k] > 0.0 && c.error[k] > 0.0 && std::isfinite(c.cpu_seconds[k]) &&
          std::isfinite(c.error[k]))
        pts.emplace_back(c.cpu_seconds[k], c.error[k]);
    if (pts.empty()) continue;
    std::sort(pts.begin(), pts.end());
    auto t = vtkSmartPointer<vtkTable>::New();
    vtkNew<vtkDoubleArray> x, y;
    x->SetName("cpu");
    y->SetName(c.label.c_str());
    for (const auto& [a, b] : pts) {
      x->InsertNextValue(a);
      y->InsertNextValue(b);
    }
    t->AddColumn(x);
    t->AddColumn(y);
    // A single measurement is a marker: a line plot of one point draws nothing (and VTK says so).
    auto* line = vtkPlotPoints::SafeDownCast(
        cw.chart->AddPlot(pts.size() > 1 ? vtkChart::LINE : vtkChart::POINTS));
    line->SetInputData(t, 0, 1);
    const Colour col = palette(i);
    line->SetColor(uc(col[0]), uc(col[1]), uc(col[2]), 255);
    line->SetWidth(2.5f);
    line->SetMarkerStyle(markers[i % std::size(markers)]);
    line->SetMarkerSize(9.0f);
    line->SetLabel(c.label);
    ++drawn;
  }
  if (drawn == 0) throw InputError(png_path, 0, 0, "", "no curve with positive time and error");
  for (int axis : {vtkAxis::BOTTOM, vtkAxis::LEFT}) cw.chart->GetAxis(axis)->SetLogScale(true);
  cw.legend(vtkChartLegend::RIGHT);
  cw.write(png_path);
  return drawn;
}

ImageStatistics image_statistics(const std::string& png_path) {
  std::error_code ec;
  if (!fs::is_regular_file(png_path, ec)) throw InputError(png_path, 0, 0, "", "no such file");
  vtkNew<ErrorCollector> errors;
  vtkNew<vtkPNGReader> reader;
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  if (!reader->CanReadFile(png_path.c_str())) {
    throw InputError(png_path, 0, 0, "", "not a PNG file");
  }
  reader->SetFileName(png_path.c_str());
  reader->Update();
  vtkImageData* img = reader->GetOutput();
  auto* px = img ? vtkUnsignedCharArray::SafeDownCast(img->GetPointData()->GetScalars()) : nullptr;
  if (errors->errors() || !px) {
    throw InputError(png_path, 0, 0, "",
                     "cannot read the PNG (8 bits a channel expected): " + errors->text());
  }
  int dims[3];
  img->GetDimensions(dims);
  ImageStatistics st;
  st.width = dims[0];
  st.height = dims[1];
  const int nc = px->GetNumberOfComponents();
  const vtkIdType n = px->GetNumberOfTuples();
  if (n == 0) return st;
  const unsigned char* p = px->GetPointer(0);
  double sum = 0.0, sum2 = 0.0;
  std::vector<std::uint32_t> colours(static_cast<std::size_t>(n));
  for (vtkIdType i = 0; i < n; ++i) {
    const unsigned char* q = p + i * nc;
    const unsigned r = q[0], g = nc >= 3 ? q[1] : q[0], b = nc >= 3 ? q[2] : q[0];
    const double y = 0.299 * r + 0.587 * g + 0.114 * b;
    sum += y;
    sum2 += y * y;
    colours[static_cast<std::size_t>(i)] = (r << 16) | (g << 8) | b;
  }
  st.mean_luminance = sum / static_cast<double>(n);
  st.std_luminance = std::sqrt(
      std::max(0.0, sum2 / static_cast<double>(n) - st.mean_luminance * st.mean_luminance));
  std::sort(colours.begin(), colours.end());
  st.colours = std::unique(colours.begin(), colours.end()) - colours.begin();
  return st;
}

}  // namespace wetsep::render
