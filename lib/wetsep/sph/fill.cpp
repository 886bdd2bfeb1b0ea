#include "wetsep/sph/fill.hpp"

#include <cmath>

#include "wetsep/core/error.hpp"

namespace wetsep::sph {

FluidFill fill_box(const Box& box, double level, double dx, const Tait& eos, double g) {
  if (!(dx > 0.0)) throw Error("fluid fill: the particle spacing must be positive");
  const double top = std::min(box.max.z(), level);
  FluidFill f;
  const Vec3 size = box.size();
  const int nx = static_cast<int>(std::floor(size.x() / dx + 1e-9));
  const int ny = static_cast<int>(std::floor(size.y() / dx + 1e-9));
  const int nz = static_cast<int>(std::floor((top - box.min.z()) / dx + 1e-9));
  if (nx <= 0 || ny <= 0 || nz <= 0) return f;
  const double cells = double(nx) * ny * nz;
  if (cells > 5e8) throw Error("fluid fill: " + std::to_string(cells) + " particles is too many");
  f.x.reserve(static_cast<std::size_t>(cells));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Vec3 p = box.min + dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        const double rho = eos.density(eos.rho0 * g * (top - p.z()));
        f.x.push_back(p);
        f.density.push_back(rho);
        f.mass.push_back(rho * dx * dx * dx);
      }
  return f;
}

}  // namespace wetsep::sph
