// Pictures with VTK's OpenGL back end: snapshots of a run's series (point sprites shaded as
// spheres, translucent fluid points and walls); the charts and image statistics are in
// charts.cpp. With io/, the only layer that includes VTK; it draws off screen on the X display
// held by DisplayGuard (display.hpp).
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
#include <vtkXMLPPolyDataReader.h>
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
#include "wetsep/render/render_detail.hpp"

namespace wetsep::render {

using namespace detail;

namespace {

namespace fs = std::filesystem;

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
  // A part of a run across ranks: a .pvtp naming one piece per rank, read together.
  vtkSmartPointer<vtkXMLReader> reader;
  if (file.extension() == ".pvtp")
    reader = vtkSmartPointer<vtkXMLPPolyDataReader>::New();
  else
    reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  reader->SetFileName(file.string().c_str());
  reader->Update();
  vtkPolyData* out = vtkPolyData::SafeDownCast(reader->GetOutputDataObject(0));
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

// In the case frame (e1, e2, up; core/up.hpp): front along e2 with up up, side along -e1, top
// along -up with e2 up, iso along (e1 + e2 - up) / sqrt(3). With up = +z: front along +y, z up.
Camera camera_of(View view, const UpAxis& up_axis) {
  const double s = 1.0 / std::sqrt(3.0);
  Camera c{{s, s, -s}, {0, 0, 1}};  // iso
  if (view == View::front) c = {{0, 1, 0}, {0, 0, 1}};
  if (view == View::side) c = {{-1, 0, 0}, {0, 0, 1}};
  if (view == View::top) c = {{0, 0, -1}, {0, 1, 0}};
  auto world = [&](const std::array<double, 3>& f) {
    const Vec3 w = up_axis.from_frame(Vec3(f[0], f[1], f[2]));
    return std::array<double, 3>{w[0], w[1], w[2]};
  };
  return {world(c.direction), world(c.up)};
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
void place_camera(vtkRenderer* renderer, View view, const UpAxis& up_axis, const Bounds& bounds,
                  double aspect) {
  const Camera c = camera_of(view, up_axis);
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
void draw_frame(vtkRenderWindow* window, const FrameData& data, View view, const UpAxis& up,
                const std::string& title, int width, int height) {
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
  place_camera(renderer, view, up, bounds, static_cast<double>(width) / height);

  window->GetRenderers()->RemoveAllItems();
  window->AddRenderer(renderer);
  window->Render();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// What the snapshots and the charts share (render_detail.hpp)

namespace detail {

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

void check_png_path(const std::string& png_path) {
  if (png_path.empty()) throw InputError("", 0, 0, "-o", "no output file given");
  const fs::path parent = fs::path(png_path).parent_path();
  if (!parent.empty()) create_output_dir(parent);
}

}  // namespace detail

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

UpAxis run_up_axis(const std::string& run_dir, const std::string& given) {
  if (!given.empty()) {
    try {
      return up_from_name(given);
    } catch (const Error& e) {
      throw InputError(given, 0, 0, "--up", e.what());
    }
  }
  std::ifstream f(fs::path(run_dir) / "run.json");
  if (!f) return {};
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  const std::string key = "\"up\": \"";
  const std::size_t at = text.find(key);
  if (at == std::string::npos) return {};
  const std::size_t end = text.find('"', at + key.size());
  if (end == std::string::npos) return {};
  try {
    return up_from_name(text.substr(at + key.size(), end - at - key.size()));
  } catch (const Error& e) {
    throw InputError((fs::path(run_dir) / "run.json").string(), 0, 0, "up", e.what());
  }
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
  const UpAxis up = run_up_axis(base.string(), options.up);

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
      draw_frame(window, data, view, up, title, options.width, options.height);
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

}  // namespace wetsep::render
