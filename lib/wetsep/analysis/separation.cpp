#include "wetsep/analysis/separation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/core/exact_sum.hpp"

namespace wetsep::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double ratio(long long a, long long b) {
  return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : kNaN;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}
}  // namespace

SeparationSetup make_separation_setup(const std::vector<std::string>& names,
                                      const std::vector<double>& densities, double fluid_density,
                                      double floor, double initial_level,
                                      std::optional<double> height, double max_diameter,
                                      double criterion, const UpAxis& up) {
  SeparationSetup s;
  s.up = up;
  s.class_names = names;
  s.class_density = densities;
  for (double rho : densities)
    s.product.push_back(rho < fluid_density   ? Product::float_product
                        : rho > fluid_density ? Product::sink_product
                                              : Product::neither);
  s.floor = floor;
  s.initial_level = initial_level;
  s.height = height.value_or(0.5 * (floor + initial_level));
  s.criterion = criterion;
  s.surface_band = 2.0 * max_diameter;
  return s;
}

double free_surface_level(const std::vector<double>& fluid_z, double floor, double dx,
                          double full_below, const OverRanks* ranks) {
  if (dx <= 0.0 || (fluid_z.empty() && !ranks)) return floor;
  double top = floor;
  for (double z : fluid_z) top = std::max(top, z);
  if (ranks) ranks->max(&top, 1);
  const int n = std::max(1, static_cast<int>(std::ceil((top - floor) / dx)) + 1);
  std::vector<long long> count(n, 0);
  for (double z : fluid_z) {
    const int k = static_cast<int>(std::floor((z - floor) / dx));
    if (k >= 0 && k < n) ++count[k];
  }
  if (ranks) ranks->sum(count.data(), n);
  long long fullest = 0;
  const int below = std::clamp(static_cast<int>((full_below - floor) / dx), 1, n);
  for (int k = 0; k < below; ++k) fullest = std::max(fullest, count[k]);
  if (fullest == 0) return floor;
  const double full = static_cast<double>(fullest);
  for (int k = n - 1; k >= 0; --k)
    if (static_cast<double>(count[k]) >= 0.5 * full) {
      // Particles sit half a spacing below the surface they represent; the layer's mean height
      // plus dx/2 is the surface.
      ExactSum sum;
      for (double z : fluid_z) {
        const int kk = static_cast<int>(std::floor((z - floor) / dx));
        if (kk == k) sum.add(z);
      }
      if (ranks) {
        long long w[ExactSum::kWords];
        sum.to_words(w);
        ranks->sum(w, ExactSum::kWords);
        sum.from_words(w);
      }
      return sum.value() / static_cast<double>(count[k]) + 0.5 * dx;
    }
  return floor;
}

std::vector<double> heights(const std::vector<Vec3>& x, const UpAxis& up) {
  std::vector<double> h(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) h[i] = up.height(x[i]);
  return h;
}

SeparationState evaluate_separation(const SeparationSetup& s, const std::vector<Vec3>& x,
                                    const std::vector<int>& cls, double level,
                                    const OverRanks* ranks) {
  SeparationState st;
  st.level = level;
  const std::size_t nc = s.class_names.size();
  st.cls.assign(nc, ClassSeparation{});
  const double middle = 0.5 * (s.floor + level);
  std::vector<ExactSum> sum(nc), sum2(nc);
  // The classes' sums over the ranks: 5 counts and ExactSum's words of one sum per class.
  const auto over_ranks = [&](std::vector<ExactSum>& sums, bool counts) {
    if (!ranks) return;
    constexpr int kw = ExactSum::kWords;
    const int per = (counts ? 5 : 0) + kw;
    std::vector<long long> w(nc * per);
    for (std::size_t c = 0; c < nc; ++c) {
      long long* at = w.data() + c * per;
      const ClassSeparation& k = st.cls[c];
      if (counts)
        at[0] = k.count, at[1] = k.top, at[2] = k.bottom, at[3] = k.floating, at[4] = k.above,
        at += 5;
      sums[c].to_words(at);
    }
    ranks->sum(w.data(), static_cast<int>(w.size()));
    for (std::size_t c = 0; c < nc; ++c) {
      const long long* at = w.data() + c * per;
      ClassSeparation& k = st.cls[c];
      if (counts)
        k.count = at[0], k.top = at[1], k.bottom = at[2], k.floating = at[3], k.above = at[4],
        at += 5;
      sums[c].from_words(at);
    }
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int c = cls[i];
    if (c < 0 || static_cast<std::size_t>(c) >= nc) continue;
    ClassSeparation& k = st.cls[c];
    const double z = s.up.height(x[i]);
    ++k.count;
    sum[c].add(z);
    (z >= middle ? k.top : k.bottom) += 1;
    if (z >= level - s.surface_band) ++k.floating;
    if (z >= s.height) ++k.above;
  }
  over_ranks(sum, true);
  long long float_total = 0, sink_total = 0, float_right = 0, sink_right = 0;
  long long float_class_total = 0, sink_class_total = 0;
  bool separated = true, any = false;
  for (std::size_t c = 0; c < nc; ++c) {
    ClassSeparation& k = st.cls[c];
    if (k.count > 0) k.mean_z = sum[c].value() / static_cast<double>(k.count);
    float_total += k.above;
    sink_total += k.count - k.above;
    if (s.product[c] == Product::float_product) {
      float_right += k.above;
      float_class_total += k.count;
      separated = separated && k.count > 0 && k.above >= s.criterion * static_cast<double>(k.count);
      any = true;
    } else if (s.product[c] == Product::sink_product) {
      sink_right += k.count - k.above;
      sink_class_total += k.count;
      separated = separated && k.count > 0 &&
                  (k.count - k.above) >= s.criterion * static_cast<double>(k.count);
      any = true;
    }
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int c = cls[i];
    if (c < 0 || static_cast<std::size_t>(c) >= nc) continue;
    const double d = s.up.height(x[i]) - st.cls[c].mean_z;
    sum2[c].add(d * d);
  }
  over_ranks(sum2, false);
  for (std::size_t c = 0; c < nc; ++c)
    if (st.cls[c].count > 0)
      st.cls[c].std_z = std::sqrt(sum2[c].value() / static_cast<double>(st.cls[c].count));
  st.float_purity = ratio(float_right, float_total);
  st.float_recovery = ratio(float_right, float_class_total);
  st.sink_purity = ratio(sink_right, sink_total);
  st.sink_recovery = ratio(sink_right, sink_class_total);
  st.separated = any && separated;
  return st;
}

std::optional<double> separation_time(const std::string& stats_csv) {
  std::ifstream f(stats_csv);
  if (!f) throw Error("cannot read " + stats_csv);
  std::string line;
  if (!std::getline(f, line)) return std::nullopt;
  const std::vector<std::string> head = split(line);
  const auto it = std::find(head.begin(), head.end(), "separated");
  if (it == head.end()) throw Error(stats_csv + " has no column 'separated'");
  const std::size_t col = static_cast<std::size_t>(it - head.begin());
  while (std::getline(f, line)) {
    const std::vector<std::string> row = split(line);
    if (row.size() > col && row[col] == "1") return std::stod(row[0]);
  }
  return std::nullopt;
}

namespace {
// Classes without particles (NaN fraction) are left out: the curve runs between the others.
std::optional<double> crossing(const std::vector<PartitionPoint>& all, double level) {
  std::vector<PartitionPoint> p;
  for (const PartitionPoint& q : all)
    if (!std::isnan(q.sink_fraction)) p.push_back(q);
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    const double a = p[i].sink_fraction, b = p[i + 1].sink_fraction;
    if (a <= level && b >= level && b > a)
      return p[i].density + (level - a) / (b - a) * (p[i + 1].density - p[i].density);
    if (a == level) return p[i].density;
  }
  if (!p.empty() && p.back().sink_fraction == level) return p.back().density;
  return std::nullopt;
}
}  // namespace

PartitionCurve partition_curve(const SeparationSetup& s, const SeparationState& state) {
  PartitionCurve c;
  for (std::size_t k = 0; k < s.class_names.size(); ++k) {
    const ClassSeparation& cs = state.cls[k];
    c.points.push_back({s.class_names[k], s.class_density[k], cs.count, cs.count - cs.above,
                        ratio(cs.count - cs.above, cs.count)});
  }
  std::stable_sort(
      c.points.begin(), c.points.end(),
      [](const PartitionPoint& a, const PartitionPoint& b) { return a.density < b.density; });
  c.rho25 = crossing(c.points, 0.25);
  c.rho50 = crossing(c.points, 0.5);
  c.rho75 = crossing(c.points, 0.75);
  if (c.rho25 && c.rho75) c.ep = 0.5 * (*c.rho75 - *c.rho25);
  return c;
}

void write_partition_csv(const std::string& path, const PartitionCurve& c) {
  std::ostringstream o;
  o << "class,density,count,sink,sink_fraction\n";
  for (const PartitionPoint& p : c.points) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", p.sink_fraction);
    o << p.name << ',' << p.density << ',' << p.total << ',' << p.sink << ','
      << (std::isnan(p.sink_fraction) ? std::string() : std::string(buf)) << '\n';
  }
  io::write_file_atomically(path, o.str());
}

}  // namespace wetsep::analysis
