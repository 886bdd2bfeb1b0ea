// Checkpoints: the complete state of a run, written atomically, read back bit for bit.
#include "wetsep/solver/simulation.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/fluid_parts.hpp"
#include "wetsep/solver/run_support.hpp"
#include "wetsep/solver/solid_parts.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep {

namespace {
constexpr std::uint64_t kCheckpointMagic = 0x4b43504553544557ULL;  // "WETSEPCK"
// 5: the unstable stop's message; 6: the particles' order (order_cell), the solids in pieces;
// 7: the fluid particles' order (order_cell) and drift since their renumbering, the fluid in
// pieces, the list of pieces before the phases
constexpr std::uint32_t kCheckpointVersion = 7;
constexpr std::uint64_t kPieceMagic = 0x4b50504553544557ULL;  // "WETSEPPK"
// The file of rank k's piece of a checkpoint, relative to the checkpoint's folder.
std::string piece_name(const std::string& checkpoint, int k) {
  return std::filesystem::path(checkpoint).filename().string() + ".pieces/rank_" +
         std::to_string(k) + ".bin";
}
}  // namespace

std::string Simulation::write_checkpoint(const std::string& path_in) {
  if (path_in.empty() && last_checkpoint_step_ == step_ && !checkpoints_written_.empty())
    return checkpoints_written_.back();  // this state is on disk already
  std::string path = path_in;
  if (path.empty()) {
    std::ostringstream name;
    name << out_dir_ << "/checkpoints/step_" << std::setw(9) << std::setfill('0') << step_
         << ".ckpt";
    path = name.str();
  }
  io::BinaryWriter w;
  w.put(kCheckpointMagic);
  w.put(kCheckpointVersion);
  w.put_string(scene_.checksum);
  w.put_string(unstable_reason_);  // empty but for the state the stability monitor stopped
  w.put(time_);
  w.put(step_);
  w.put(frame_);
  w.put(dt_);
  w.put(next_output_);
  w.put(next_checkpoint_);
  w.put(next_id_);
  std::ostringstream rng;
  rng << rng_;
  w.put_string(rng.str());
  w.put_vector(inserted_);
  w.put_vector(removed_);
  w.put_vector(retry_step_);
  w.put_vector(inserted_mass_);
  std::array<std::vector<double>, 2> product_mass = product_mass_;
  if (transport_)  // (each rank's share of the products: the checkpoint holds their sum)
    for (auto& m : product_mass) transport_->sum(m.data(), static_cast<int>(m.size()));
  w.put_vector(product_mass[0]);
  w.put_vector(product_mass[1]);
  w.put(product_mass_last_row_[0]);
  w.put(product_mass_last_row_[1]);
  w.put(last_row_time_);
  // The phases decomposed over ranks are in pieces, one per rank, each its own particles (the
  // solids' state, then the fluid particles' fields), written before this file names them.
  const bool pieces = parts_ || fparts_;
  if (pieces) {
    const int rank = transport_->rank(), ranks = transport_->size();
    io::BinaryWriter pw;
    pw.put(kPieceMagic);
    pw.put(kCheckpointVersion);
    pw.put(step_);
    pw.put(rank);
    pw.put(ranks);
    if (parts_) {
      std::vector<char> own(solids_->particles().size(), 0);
      for (std::size_t i = 0; i < own.size(); ++i) own[i] = parts_->owns(static_cast<int>(i));
      solids_->save_state(pw, &own);
    }
    if (fparts_) {
      std::vector<char> own(fluid_->particles().size(), 0);
      for (std::size_t i = 0; i < own.size(); ++i) own[i] = fluid_->owns(i);
      fluid_->save_particles(pw, &own);
    }
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    const std::filesystem::path piece = folder / piece_name(path, rank);
    std::filesystem::create_directories(piece.parent_path());
    io::write_file_atomically(piece.string(), pw.bytes());
    double written = 1.0;  // (every piece on disk before the checkpoint names them)
    transport_->max(&written, 1);
    w.put<std::uint64_t>(ranks);
    for (int k = 0; k < ranks; ++k) w.put_string(piece_name(path, k));
  } else {
    w.put<std::uint64_t>(0);
  }
  // The solids: in this file (1), or in the pieces (2).
  w.put<std::uint8_t>(solids_ ? (parts_ ? 2 : 1) : 0);
  if (solids_ && !parts_) solids_->save_state(w);
  // The fluid: in this file (1), or its particles in the pieces and the rest here (2): the wall
  // particles' weights from the rank whose box holds each, the counts summed.
  w.put<std::uint8_t>(fluid_ ? (fparts_ ? 2 : 1) : 0);
  if (fluid_) {
    if (!fparts_) {
      fluid_->save_state(w);
    } else {
      const sph::WallParticles& wp = fluid_->wall_particles();
      std::vector<double> wet(wp.size(), 0.0);
      for (std::size_t i = 0; i < wp.size(); ++i)
        if (fparts_->owner_by_position(wp.x[i]) == transport_->rank()) wet[i] = wp.wet[i];
      transport_->sum(wet.data(), static_cast<int>(wet.size()));
      long long counts[2] = {fluid_->removed(), fluid_->pushed_back()};
      transport_->sum(counts, 2);
      fluid_->save_rest(w, wet, counts[0], counts[1]);
    }
    w.put(fluid_drift_);
    w.put(timings_.bound_cfl);
    w.put(timings_.bound_viscous);
    w.put(timings_.bound_force);
    w.put(timings_.bound_fixed);
  }
  w.put<std::uint8_t>(coupling_ ? 1 : 0);
  if (coupling_) {
    const long long clamps = fluid_fraction_clamps();  // (across ranks: their sum)
    w.put(clamps);
  }
  std::vector<io::SeriesEntry> entries;
  if (series_) entries = series_->entries();
  w.put<std::uint64_t>(entries.size());
  for (const auto& e : entries) {
    w.put(e.time);
    w.put_string(e.part);
    w.put_string(e.file);
  }
  w.put<std::uint64_t>(wall_files_.size());
  for (const auto& f : wall_files_) w.put_string(f);
  if (root_) io::write_file_atomically(path, w.bytes());  // (last: it names the pieces)
  if (!path_in.empty()) return path;
  last_checkpoint_step_ = step_;
  // Keep the last `keep` interval checkpoints (the file first, then its pieces).
  checkpoints_written_.push_back(path);
  while (static_cast<int>(checkpoints_written_.size()) > std::max(scene_.checkpoint.keep, 1)) {
    std::error_code ec;
    if (root_) std::filesystem::remove(checkpoints_written_.front(), ec);
    if (parts_ || fparts_) {
      const std::filesystem::path folder =
          std::filesystem::path(checkpoints_written_.front()).parent_path();
      std::filesystem::remove(folder / piece_name(checkpoints_written_.front(), transport_->rank()),
                              ec);
      if (root_) {  // (the folder once it is empty; the others' pieces may still be there)
        double removed = 1.0;
        transport_->max(&removed, 1);
        std::filesystem::remove_all(
            folder / (std::filesystem::path(checkpoints_written_.front()).filename().string() +
                      ".pieces"),
            ec);
      } else {
        double removed = 1.0;
        transport_->max(&removed, 1);
      }
    }
    checkpoints_written_.erase(checkpoints_written_.begin());
  }
  return path;
}

void Simulation::read_checkpoint(const std::string& path) {
  try {
    read_checkpoint_unchecked(path);
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(path, 0, 0, "", e.what());
  }
}

void Simulation::read_checkpoint_unchecked(const std::string& path) {
  io::BinaryReader r(io::read_file(path), path);
  if (r.get<std::uint64_t>() != kCheckpointMagic) throw Error("not a wetsep checkpoint");
  const auto version = r.get<std::uint32_t>();
  if (version != kCheckpointVersion)
    throw Error(path + ": checkpoint format version " + std::to_string(version) +
                " is not supported (this wetsep reads version " +
                std::to_string(kCheckpointVersion) + ")");
  const std::string checksum = r.get_string();
  const std::string unstable = r.get_string();
  if (!unstable.empty())
    throw Error(
        "this checkpoint holds the state in which the run went unstable (" + unstable +
        "); it is for a look, not for a restart: continue from an interval checkpoint written "
        "before it (checkpoints/step_*.ckpt), e.g. with a smaller time step");
  if (checksum != scene_.checksum)
    log_.warn(
        "the case file or its profile changed since the checkpoint was written (checksum " +
        checksum + " -> " + scene_.checksum +
        (scene_.profile.empty() ? std::string(", no profile") : ", profile " + scene_.profile) +
        "); continuing with the new settings");
  time_ = r.get<double>();
  step_ = r.get<long long>();
  frame_ = r.get<long long>();
  const double dt = r.get<double>();
  if (fluid_) dt_ = dt;
  if (!fluid_ && dt != dt_)
    throw Error(path + ": checkpoint time step " + std::to_string(dt) +
                " differs from the case's " + std::to_string(dt_));
  next_output_ = r.get<double>();
  next_checkpoint_ = r.get<double>();
  next_id_ = r.get<std::uint64_t>();
  std::istringstream rng(r.get_string());
  rng >> rng_;
  inserted_ = r.get_vector<long long>();
  removed_ = r.get_vector<long long>();
  retry_step_ = r.get_vector<long long>();
  inserted_mass_ = r.get_vector<double>();
  product_mass_[0] = r.get_vector<double>();
  product_mass_[1] = r.get_vector<double>();
  product_mass_last_row_[0] = r.get<double>();
  product_mass_last_row_[1] = r.get<double>();
  last_row_time_ = r.get<double>();
  if (inserted_.size() != scene_.classes.size() || inserted_mass_.size() != scene_.classes.size() ||
      product_mass_[0].size() != scene_.classes.size())
    throw Error(path + ": checkpoint has a different number of particle classes than the case");
  // The pieces of the phases decomposed over ranks, from any number of ranks.
  std::vector<io::BinaryReader> pieces;
  {
    const auto n = r.get<std::uint64_t>();
    if (n > 1000000) throw Error(path + ": corrupt list of checkpoint pieces");
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    for (std::uint64_t k = 0; k < n; ++k) {
      const std::string file = (folder / r.get_string()).string();
      pieces.emplace_back(io::read_file(file), file);
      io::BinaryReader& pr = pieces.back();
      if (pr.get<std::uint64_t>() != kPieceMagic || pr.get<std::uint32_t>() != kCheckpointVersion)
        throw Error(file + ": not a piece of a wetsep checkpoint of this version");
      const auto step = pr.get<long long>();
      const auto rank = pr.get<int>();
      const auto ranks = pr.get<int>();
      if (step != step_ || rank != static_cast<int>(k) || ranks != static_cast<int>(n))
        throw Error(file + ": a piece of another checkpoint (step " + std::to_string(step) +
                    ", rank " + std::to_string(rank) + " of " + std::to_string(ranks) +
                    "), not of step " + std::to_string(step_));
    }
  }
  const auto in_pieces = [&](std::uint8_t how, const char* phase) {
    if (how == 2 && pieces.empty())
      throw Error(path + ": the " + std::string(phase) + " are in pieces, but none is listed");
    return how == 2;
  };
  const auto solids_in = r.get<std::uint8_t>();
  if ((solids_in != 0) != (solids_ != nullptr))
    throw Error(path + ": the checkpoint and the case differ in having solid particles");
  if (transport_ && !root_)  // (the products' sums are rank 0's share)
    for (auto& m : product_mass_) std::fill(m.begin(), m.end(), 0.0);
  if (solids_) {
    if (retry_step_.size() != inserted_.size())
      throw Error("inconsistent particle arrays (corrupt checkpoint)");
    if (!in_pieces(solids_in, "solids"))
      solids_->load_state(r);
    else
      solids_->load_state(pieces);
    const SolidParticles& p = solids_->particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.cls[i] < 0 || p.cls[i] >= static_cast<int>(scene_.classes.size()) ||
          p.material[i] < 0 || p.material[i] >= static_cast<int>(scene_.materials.size()))
        throw Error("particle " + std::to_string(p.id[i]) +
                    " refers to a class or material the case does not define");
  }
  const auto fluid_in = r.get<std::uint8_t>();
  if ((fluid_in != 0) != (fluid_ != nullptr))
    throw Error(path + ": the checkpoint and the case differ in having a fluid");
  if (fluid_) {
    if (!in_pieces(fluid_in, "fluid particles"))
      fluid_->load_state(r, time_);
    else
      fluid_->load_state(pieces, r, time_);
    if (transport_ && !root_) {  // (the counts are rank 0's share)
      fluid_->set_removed(0);
      fluid_->set_pushed_back(0);
    }
    fluid_drift_ = r.get<double>();
    timings_.bound_cfl = r.get<long long>();
    timings_.bound_viscous = r.get<long long>();
    timings_.bound_force = r.get<long long>();
    timings_.bound_fixed = r.get<long long>();
  }
  for (const io::BinaryReader& pr : pieces)
    if (!pr.at_end()) throw Error(pr.name() + ": trailing data in checkpoint piece");
  if ((r.get<std::uint8_t>() != 0) != (coupling_ != nullptr))
    throw Error(path + ": the checkpoint and the case differ in coupling fluid and solids");
  if (coupling_) {
    const long long clamps = r.get<long long>();
    coupling_->set_clamped_total(transport_ && !root_ ? 0 : clamps);  // (rank 0's share)
  }
  if (solids_) solids_->set_wall_time(time_);
  std::vector<io::SeriesEntry> entries(r.get<std::uint64_t>());
  for (auto& e : entries) {
    e.time = r.get<double>();
    e.part = r.get_string();
    e.file = r.get_string();
  }
  wall_files_.resize(r.get<std::uint64_t>());
  for (auto& f : wall_files_) f = r.get_string();
  if (!r.at_end()) throw Error(path + ": trailing data in checkpoint");
  if (options_.write_output) {
    std::filesystem::create_directories(out_dir_);
    series_ = std::make_unique<io::VtkSeries>(
        out_dir_, scene_.name, io::compression_from_string(scene_.output.compression),
        std::move(entries), time_, root_);
  }
}

}  // namespace wetsep
