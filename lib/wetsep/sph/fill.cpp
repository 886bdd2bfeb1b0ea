#include "wetsep/sph/fill.hpp"

#include <algorithm>
#include <cmath>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/wall_sampling.hpp"

namespace wetsep::sph {

std::vector<Vec3> lattice_in_box(const Box& world_box, double level, double dx, const UpAxis& up) {
  if (!(dx > 0.0)) throw Error("fluid fill: the particle spacing must be positive");
  const Box box = up.to_frame(world_box);  // (e1, e2, up): with up = +z the box itself
  const double top = std::min(box.max.z(), level);
  std::vector<Vec3> x;
  const Vec3 size = box.size();
  const int nx = static_cast<int>(std::floor(size.x() / dx + 1e-6));
  const int ny = static_cast<int>(std::floor(size.y() / dx + 1e-6));
  const int nz = static_cast<int>(std::floor((top - box.min.z()) / dx + 1e-6));
  if (nx <= 0 || ny <= 0 || nz <= 0) return x;
  const double cells = double(nx) * ny * nz;
  if (cells > 5e8) throw Error("fluid fill: " + std::to_string(cells) + " particles is too many");
  x.reserve(static_cast<std::size_t>(cells));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        x.push_back(up.from_frame(box.min + dx * Vec3(i + 0.5, j + 0.5, k + 0.5)));
  return x;
}

FluidFill fill_box(const Box& box, double level, double dx, const Tait& eos, double g,
                   const UpAxis& up) {
  FilledRegion region;
  region.x = lattice_in_box(box, level, dx, up);
  region.level = std::min(up.to_frame(box).max.z(), level);
  return hydrostatic_fill(region, dx, eos, g, up);
}

LatticeFill fill_regions(const std::vector<FluidFillRegion>& fills, const std::string& file,
                         const std::vector<std::shared_ptr<const MeshWall>>& walls,
                         const std::vector<std::string>& wall_names, double dx, const Box& domain,
                         std::array<bool, 3> periodic, const UpAxis& up) {
  auto fail = [&](const SourceRef& at, const std::string& key, const std::string& msg) {
    throw InputError(at.file.empty() ? file : at.file, at.line, at.column, key, msg);
  };
  std::vector<std::unique_ptr<SignedDistance>> sd;
  for (const auto& w : walls)
    sd.push_back(std::make_unique<SignedDistance>(w->reference_mesh(), w->tree()));
  std::vector<WallPose> pose0;  // the walls where the fluid is filled in, at t = 0
  for (const auto& w : walls) pose0.push_back(w->pose(0.0));
  LatticeFill out;
  for (std::size_t k = 0; k < fills.size(); ++k) {
    const FluidFillRegion& r = fills[k];
    const std::string key = "fluid.fill[" + std::to_string(k) + "]";
    Box box = r.box;
    int wall = -1;
    if (r.kind == FluidFillRegion::Kind::wall) {
      for (std::size_t w = 0; w < walls.size(); ++w)
        if (wall_names[w] == r.wall) wall = static_cast<int>(w);
      box = walls[wall]->world_bounds(0.0);
    }
    const Box fbox = up.to_frame(box);  // along (e1, e2, up)
    const double level = std::min(r.level.value_or(fbox.max.z()), fbox.max.z());
    for (int a = 0; a < 3; ++a) {
      const double extent = a == 2 ? level - fbox.min.z() : fbox.size()[a];
      if (extent < 4.0 * dx && !periodic[up.frame_axis()[a]])
        fail(r.where, key,
             "the spacing " + std::to_string(dx) + " m is too coarse: the fill region is " +
                 std::to_string(extent) + " m across along " +
                 std::string(1, up.frame_axis_name(a)) +
                 ", fewer than 4 particles; make fluid.spacing at most " +
                 std::to_string(extent / 4.0) + " m");
    }
    const Vec3 origin = up.from_frame(fbox.min + Vec3::Constant(0.5 * dx));
    if (k == 0) out.origin = origin;
    FilledRegion fl;
    fl.level = level;
    long long outside = 0, total = 0;
    for (const Vec3& p : lattice_in_box(box, level, dx, up)) {
      bool in_period = true;
      for (int a = 0; a < 3; ++a)
        if (periodic[a] && (p[a] < domain.min[a] || p[a] >= domain.max[a])) in_period = false;
      if (!in_period) continue;
      ++total;
      // The nearest wall decides the side. Wall particles sit on the same lattice behind the
      // wall, so keeping every lattice point in front of it leaves exactly one spacing between
      // the water and the wall particles, wherever the wall cuts the lattice.
      double best = 1e300, best_abs = 1e300;
      for (std::size_t w = 0; w < walls.size(); ++w) {
        if (wall >= 0 && static_cast<int>(w) != wall) continue;
        const double d = (*sd[w])(pose0[w].to_reference(p));
        if (std::abs(d) < best_abs) best_abs = std::abs(d), best = d;
      }
      if (!walls.empty() && best < 0.0) {
        ++outside;
        continue;
      }
      fl.x.push_back(p);
      out.floor = std::min(out.floor, up.height(p) - 0.5 * dx);
      out.top = std::max(out.top, level);
    }
    if (fl.x.empty() || (r.kind == FluidFillRegion::Kind::box && outside > total / 2))
      fail(r.where, key,
           "the fill region holds no fluid inside the walls (" + std::to_string(outside) + " of " +
               std::to_string(total) +
               " lattice points lie on the solid side of a wall); place it inside a container");
    out.regions.push_back(std::move(fl));
  }
  return out;
}

FluidFill hydrostatic_fill(const FilledRegion& region, double dx, const Tait& eos, double g,
                           const UpAxis& up) {
  FluidFill f;
  f.x = region.x;
  f.density.resize(region.x.size());
  f.mass.resize(region.x.size());
  for (std::size_t i = 0; i < region.x.size(); ++i) {
    f.density[i] = hydrostatic_density(eos, g, region.level - up.height(region.x[i]));
    f.mass[i] = f.density[i] * dx * dx * dx;
  }
  return f;
}

}  // namespace wetsep::sph
