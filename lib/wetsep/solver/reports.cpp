#include "wetsep/solver/reports.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/error.hpp"

namespace wetsep {

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
void append(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::app);
  if (!f) throw Error("cannot write " + path);
  f << text;
  if (!f) throw Error("error while writing " + path);
}
}  // namespace

void start_tables(const std::string& dir) {
  std::filesystem::create_directories(dir);
  io::write_file_atomically(dir + "/stats.csv", std::string());
  io::write_file_atomically(dir + "/removed.csv",
                            std::string("time,zone,class,count,class_total\n"));
}

void append_stats_row(const std::string& dir, double time, const std::vector<std::string>& classes,
                      const std::vector<ClassStats>& stats, bool header, long long clamps,
                      const analysis::SeparationSetup* setup, const analysis::SeparationState* sep,
                      const ProductStats* products, const analysis::PartitionCurve* partition) {
  std::ostringstream o;
  if (header) {
    o << "time";
    for (const auto& c : classes)
      o << ',' << c << "_count," << c << "_mean_z," << c << "_min_z," << c << "_max_z," << c
        << "_kinetic_energy," << c << "_removed";
    if (clamps >= 0) o << ",fluid_fraction_clamps";
    if (sep) {
      for (const auto& c : classes)
        o << ',' << c << "_std_z," << c << "_top," << c << "_bottom," << c << "_floating," << c
          << "_above";
      o << ",water_level,separation_height,float_purity,float_recovery,sink_purity,"
           "sink_recovery,separated";
      if (partition) o << ",cut_density,ecart_probable";
    }
    if (products) {
      o << ",fed_mass";
      for (const char* p : {"sink", "float"})
        o << ',' << p << "_product_mass," << p << "_product_mass_flow," << p << "_product_purity,"
          << p << "_product_recovery";
    }
    o << '\n';
  }
  o << num(time);
  for (const auto& s : stats)
    o << ',' << s.count << ',' << num(s.mean_z) << ',' << num(s.min_z) << ',' << num(s.max_z) << ','
      << num(s.kinetic_energy) << ',' << s.removed;
  if (clamps >= 0) o << ',' << clamps;
  if (sep) {
    for (const auto& c : sep->cls)
      o << ',' << num(c.std_z) << ',' << c.top << ',' << c.bottom << ',' << c.floating << ','
        << c.above;
    o << ',' << num(sep->level) << ',' << num(setup->height) << ',' << num(sep->float_purity) << ','
      << num(sep->float_recovery) << ',' << num(sep->sink_purity) << ',' << num(sep->sink_recovery)
      << ',' << (sep->separated ? 1 : 0);
    if (partition) {
      // The partition curve's cut density and écart probable now (NaN where the curve does not
      // reach 0.25, 0.5 or 0.75).
      const double nan = std::numeric_limits<double>::quiet_NaN();
      o << ',' << num(partition->rho50.value_or(nan)) << ',' << num(partition->ep.value_or(nan));
    }
  }
  if (products) {
    o << ',' << num(products->fed_mass);
    for (int k = 0; k < 2; ++k)
      o << ',' << num(products->mass[k]) << ',' << num(products->mass_flow[k]) << ','
        << num(products->purity[k]) << ',' << num(products->recovery[k]);
  }
  o << '\n';
  append(dir + "/stats.csv", o.str());
}

void append_fluid_row(const std::string& dir, double time, long long step, const FluidStats& s,
                      bool header) {
  std::ostringstream o;
  if (header)
    o << "time,step,fluid_particles,fluid_removed,kinetic_energy,max_speed,"
         "max_density_deviation,time_step\n";
  o << num(time) << ',' << step << ',' << s.particles << ',' << s.removed << ','
    << num(s.kinetic_energy) << ',' << num(s.max_speed) << ',' << num(s.max_density_deviation)
    << ',' << num(s.time_step) << '\n';
  if (header)
    io::write_file_atomically(dir + "/fluid.csv", o.str());
  else
    append(dir + "/fluid.csv", o.str());
}

void append_probe_row(const std::string& dir, double time, const std::vector<std::string>& columns,
                      const std::vector<double>& values, bool header) {
  std::ostringstream o;
  if (header) {
    o << "time";
    for (const auto& c : columns) o << ',' << c;
    o << '\n';
  }
  o << num(time);
  for (double v : values) o << ',' << num(v);
  o << '\n';
  if (header)
    io::write_file_atomically(dir + "/probes.csv", o.str());
  else
    append(dir + "/probes.csv", o.str());
}

void append_removed_row(const std::string& dir, double time, const std::string& zone,
                        const std::string& cls, long long count, long long total_of_class) {
  append(dir + "/removed.csv", num(time) + "," + zone + "," + cls + "," + std::to_string(count) +
                                   "," + std::to_string(total_of_class) + "\n");
}

void truncate_table_after(const std::string& path, double t) {
  std::ifstream f(path);
  if (!f) return;
  std::string line, out;
  bool first = true;
  while (std::getline(f, line)) {
    if (first) {
      out += line + "\n";
      first = false;
      continue;
    }
    const double row_t = std::strtod(line.c_str(), nullptr);
    // Rows print times to 10 digits, which may round up past t: allow for it (frames are at
    // least one time step, far more than 1e-9 t, apart).
    if (row_t <= t * (1.0 + 1e-9) + 1e-300) out += line + "\n";
  }
  f.close();
  io::write_file_atomically(path, out);
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o;
}

std::string run_json(const RunReport& r) {
  auto q = [](const std::string& s) { return "\"" + json_escape(s) + "\""; };
  std::ostringstream o;
  o << "{\n";
  o << "  \"program\": \"wetsep\",\n  \"version\": " << q(WETSEP_VERSION) << ",\n";
  o << "  \"status\": " << q(r.status) << ",\n";
  if (!r.error.empty()) o << "  \"error\": " << q(r.error) << ",\n";
  o << "  \"case\": " << q(r.case_name) << ",\n  \"case_file\": " << q(r.case_file) << ",\n";
  o << "  \"case_checksum\": " << q(r.checksum) << ",\n";
  o << "  \"up\": " << q(r.up) << ",\n";
  if (!r.profile.empty()) o << "  \"profile\": " << q(r.profile) << ",\n";
  o << "  \"models\": {";
  for (std::size_t i = 0; i < r.models.size(); ++i)
    o << (i ? ", " : "") << q(r.models[i].first) << ": " << q(r.models[i].second);
  o << "},\n";
  o << "  \"time_step\": " << num(r.time_step)
    << ",\n  \"time_step_reason\": " << q(r.time_step_reason) << ",\n";
  o << "  \"steps\": " << r.steps << ",\n  \"simulated_time\": " << num(r.end_time) << ",\n";
  o << "  \"particles\": " << r.particles << ",\n  \"threads\": " << r.threads << ",\n";
  o << "  \"ranks\": " << r.rank_count << ",\n";
  if (!r.ranks.empty()) {
    o << "  \"rank_parts\": [";
    for (std::size_t k = 0; k < r.ranks.size(); ++k) {
      const RunReport::Rank& p = r.ranks[k];
      o << (k ? ",\n    " : "\n    ") << "{\"phase\": " << q(p.phase)
        << ", \"rank\": " << k % static_cast<std::size_t>(r.rank_count)
        << ", \"owned\": " << p.owned << ", \"ghosts\": " << p.ghosts
        << ", \"messages\": " << p.messages << ", \"bytes\": " << p.bytes
        << ", \"migrated\": " << p.migrated << ", \"handovers\": " << p.handovers
        << ", \"updates\": " << p.updates << ", \"seconds\": " << p.seconds << ", \"box\": ["
        << p.box[0] << ", " << p.box[1] << ", " << p.box[2] << ", " << p.box[3] << ", " << p.box[4]
        << ", " << p.box[5] << "]}";
    }
    o << "\n  ],\n  \"rebalances\": " << r.rebalances
      << ",\n  \"last_imbalance\": " << r.last_imbalance << ",\n";
  }
  if (r.has_fluid)
    o << "  \"fluid\": {\"particles\": " << r.fluid_particles
      << ", \"wall_particles\": " << r.wall_particles
      << ", \"active_wall_particles\": " << r.active_wall_particles
      << ", \"wall_selections\": " << r.wall_selections << ", \"removed\": " << r.fluid_removed
      << ", \"put_back_from_walls\": " << r.fluid_put_back
      << ", \"steps_bound_by\": {\"cfl\": " << r.timings.bound_cfl
      << ", \"viscous\": " << r.timings.bound_viscous << ", \"force\": " << r.timings.bound_force
      << ", \"fixed\": " << r.timings.bound_fixed
      << "}, \"dem_substeps\": " << r.timings.dem_substeps
      << ", \"timing\": {\"neighbours\": " << num(r.timings.fluid_neighbours)
      << ", \"boundary\": " << num(r.timings.fluid_boundary)
      << ", \"forces\": " << num(r.timings.fluid_forces)
      << ", \"integration\": " << num(r.timings.fluid_integrate) << "}},\n";
  if (r.has_coupling)
    o << "  \"coupling\": {\"drag\": " << q(r.coupling_drag)
      << ", \"terms\": " << q(r.coupling_terms)
      << ", \"averaging_length\": " << num(r.averaging_length)
      << ", \"min_fluid_fraction\": " << num(r.min_fluid_fraction)
      << ", \"lowest_fluid_fraction\": " << num(r.lowest_fluid_fraction)
      << ", \"fluid_fraction_clamps\": " << r.fluid_fraction_clamps
      << ", \"time\": " << num(r.coupling_time) << "},\n";
  if (r.has_separation) {
    auto jnum = [](std::optional<double> v) {
      return v && std::isfinite(*v) ? num(*v) : std::string("null");
    };
    auto names = [&](const std::vector<std::string>& v) {
      std::string t = "[";
      for (std::size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + q(v[i]);
      return t + "]";
    };
    const analysis::SeparationState& f = r.separation_final;
    o << "  \"separation\": {\"height\": " << num(r.separation_height)
      << ", \"criterion\": " << num(r.separation_criterion)
      << ", \"float_classes\": " << names(r.float_classes)
      << ", \"sink_classes\": " << names(r.sink_classes)
      << ", \"time\": " << jnum(r.separation_time) << ", \"water_level\": " << num(f.level)
      << ", \"float_purity\": " << jnum(f.float_purity)
      << ", \"float_recovery\": " << jnum(f.float_recovery)
      << ", \"sink_purity\": " << jnum(f.sink_purity)
      << ", \"sink_recovery\": " << jnum(f.sink_recovery)
      << ", \"cut_density\": " << jnum(r.partition.rho50)
      << ", \"ecart_probable\": " << jnum(r.partition.ep) << "},\n";
  }
  o << "  \"classes\": [";
  for (std::size_t i = 0; i < r.classes.size(); ++i)
    o << (i ? ", " : "") << "{\"name\": " << q(r.classes[i].name)
      << ", \"inserted\": " << r.classes[i].inserted << ", \"removed\": " << r.classes[i].removed
      << "}";
  o << "],\n";
  const RunTimings& t = r.timings;
  o << "  \"wall_time\": " << num(t.total) << ",\n  \"cpu_time\": " << num(t.cpu) << ",\n";
  o << "  \"timing\": {\"setup\": " << num(t.setup)
    << ", \"neighbor_build\": " << num(t.dem.neighbor)
    << ", \"dem_contacts\": " << num(t.dem.pair_contacts)
    << ", \"wall_contacts\": " << num(t.dem.wall_contacts)
    << ", \"integration\": " << num(t.dem.integrate) << ", \"insertion\": " << num(t.insertion)
    << ", \"removal\": " << num(t.removal) << ", \"output\": " << num(t.output)
    << ", \"neighbor_builds\": " << t.dem.neighbor_builds
    << ", \"wall_cache_refreshes\": " << t.dem.wall_cache_refreshes
    << ", \"wall_cache_time\": " << num(t.dem.wall_cache_time) << "},\n";
  const MemoryReport& m = r.memory;
  o << "  \"memory\": {\"solids_bytes\": " << m.solids_bytes
    << ", \"bytes_per_solid_particle\": " << num(m.bytes_per_solid())
    << ", \"fluid_bytes\": " << m.fluid_bytes
    << ", \"bytes_per_fluid_particle\": " << num(m.bytes_per_fluid())
    << ", \"coupling_bytes\": " << m.coupling_bytes
    << ", \"resident_at_start_bytes\": " << m.resident_at_start
    << ", \"resident_at_end_bytes\": " << m.resident_now
    << ", \"peak_resident_bytes\": " << m.peak_resident << "},\n";
  o << "  \"warnings\": [";
  for (std::size_t i = 0; i < r.warnings.size(); ++i) o << (i ? ", " : "") << q(r.warnings[i]);
  o << "]\n}\n";
  return o.str();
}

}  // namespace wetsep
