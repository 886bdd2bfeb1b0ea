// Charts with VTK's context views, written to PNG off screen: the products' masses and their
// purity and recovery over time, the classes' heights, partition curves, speed against error;
// and the statistics of a picture. The snapshots of a series are in render.cpp.
#include "wetsep/render/render.hpp"

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkPointData.h>
#include <vtkRect.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "wetsep/core/error.hpp"
#include "wetsep/render/render_detail.hpp"

namespace wetsep::render {

using namespace detail;

namespace {

namespace fs = std::filesystem;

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

}  // namespace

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
  // The heights are along each run's up axis (run.json): z, or the axis the runs share.
  std::string along = "z";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const UpAxis u = run_up_axis(runs[r].run_dir);
    const std::string name = u == UpAxis{} ? "z" : "along " + u.name();
    along = r == 0 || name == along ? name : "along the runs' up axes";
  }
  cw.axis_titles("time (s)", "mean height " + along + " (m)");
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

int plot_cut_history(const std::string& stats_csv, const std::string& png_path,
                     const PlotOptions& options) {
  check_png_path(png_path);
  const CsvTable table = read_csv(stats_csv, [](const std::string& name) {
    return name == "time" || name == "cut_density" || name == "ecart_probable";
  });
  const int tc = table.column("time"), rc = table.column("cut_density"),
            ec = table.column("ecart_probable");
  if (tc < 0 || rc < 0 || ec < 0)
    throw InputError(stats_csv, 1, 0, "",
                     "needs the columns 'time', 'cut_density' and 'ecart_probable' (a run with "
                     "[separation] and classes on both sides of the water's density)");
  // Three curves: rho50, rho50 - Ep, rho50 + Ep (the band only where Ep is known).
  vtkNew<vtkTable> mid, band;
  vtkNew<vtkDoubleArray> tm, rm, tb, lo, hi;
  tm->SetName("time");
  rm->SetName("cut density rho50");
  tb->SetName("time");
  lo->SetName("rho50 - Ep");
  hi->SetName("rho50 + Ep");
  for (const auto& row : table.rows) {
    const double t = row[static_cast<std::size_t>(tc)], r = row[static_cast<std::size_t>(rc)],
                 e = row[static_cast<std::size_t>(ec)];
    if (!std::isfinite(t) || !std::isfinite(r)) continue;
    tm->InsertNextValue(t);
    rm->InsertNextValue(r);
    if (!std::isfinite(e)) continue;
    tb->InsertNextValue(t);
    lo->InsertNextValue(r - e);
    hi->InsertNextValue(r + e);
  }
  const int rows = static_cast<int>(tm->GetNumberOfTuples());
  if (rows == 0) throw InputError(stats_csv, 0, 0, "", "no row with a cut density (rho50)");
  mid->AddColumn(tm);
  mid->AddColumn(rm);
  band->AddColumn(tb);
  band->AddColumn(lo);
  band->AddColumn(hi);
  ChartWindow cw(
      options.width, options.height,
      options.title.empty() ? "Cut density and ecart probable over time" : options.title);
  cw.axis_titles("time (s)", "density (kg/m\xC2\xB3)");
  const Colour c = palette(1);
  const auto uc = [](double v) { return static_cast<unsigned char>(255 * v); };
  vtkPlot* line = cw.chart->AddPlot(vtkChart::LINE);
  line->SetInputData(mid, 0, 1);
  line->SetColor(uc(c[0]), uc(c[1]), uc(c[2]), 255);
  line->SetWidth(2.5f);
  line->SetLabel("cut density rho50");
  if (tb->GetNumberOfTuples() > 0)
    for (int k = 1; k <= 2; ++k) {
      vtkPlot* b = cw.chart->AddPlot(vtkChart::LINE);
      b->SetInputData(band, 0, k);
      b->SetColor(uc(0.4), uc(0.4), uc(0.4), 255);
      b->SetWidth(1.5f);
      b->GetPen()->SetLineType(vtkPen::DASH_LINE);
      b->SetLabel(k == 1 ? "rho50 - Ep" : "rho50 + Ep");
    }
  cw.legend(vtkChartLegend::RIGHT);
  cw.write(png_path);
  return rows;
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
