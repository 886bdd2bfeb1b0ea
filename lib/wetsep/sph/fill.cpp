#include "wetsep/sph/fill.hpp"

#include <cmath>

#include "wetsep/core/error.hpp"

namespace wetsep::sph {

std::vector<Vec3> lattice_in_box(const Box& box, double level, double dx) {
  if (!(dx > 0.0)) throw Error("fluid fill: the particle spacing must be positive");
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
      for (int i = 0; i < nx; ++i) x.push_back(box.min + dx * Vec3(i + 0.5, j + 0.5, k + 0.5));
  return x;
}

FluidFill fill_box(const Box& box, double level, double dx, const Tait& eos, double g) {
  FluidFill f;
  f.x = lattice_in_box(box, level, dx);
  const double top = std::min(box.max.z(), level);
  for (const Vec3& p : f.x) {
    const double rho = hydrostatic_density(eos, g, top - p.z());
    f.density.push_back(rho);
    f.mass.push_back(rho * dx * dx * dx);
  }
  return f;
}

}  // namespace wetsep::sph
