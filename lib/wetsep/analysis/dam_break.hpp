// Dam-break analysis: the surge front of the water against the experiment of Martin & Moyce
// (1952), in their variables Z = x_front / a and T = n t sqrt(g / a) (n^2 = height / width of
// the column). Used by the validation test and by `wetsep bench --dam-break`.
#pragma once

#include <string>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep::analysis {

// Z(T), sampled by the caller at every step.
struct FrontCurve {
  std::vector<double> T, Z;
  void add(double t, double z) { T.push_back(t), Z.push_back(z); }
  double at(double t) const;  // linear interpolation; clamped to the ends
};

// The surge front of lattice particles of spacing dx: the largest x plus half a spacing (so the
// column at rest, of width a, has its front at a).
double surge_front(const std::vector<Vec3>& x, double dx);

struct ExperimentPoint {
  double T, Z;
};
// Front rows of martin_moyce_1952.csv for one n^2 and source (default MM Table 2); throws
// wetsep::Error naming the file when it cannot be read or holds no such rows.
std::vector<ExperimentPoint> read_martin_moyce(const std::string& path, int n_squared = 2,
                                               const std::string& source = "MM_T2");

struct FrontDeviation {
  double mean = 0.0, max = 0.0;  // of |Z_sim - Z_exp| / Z_exp
  int points = 0;
};
// Deviation at the experiment's points with T <= t_max; `shift` > 0 delays the experiment's
// release (the gate-lag treatment: Z_sim(T - shift) is compared with Z_exp(T)).
FrontDeviation front_deviation(const FrontCurve& sim, const std::vector<ExperimentPoint>& exp,
                               double t_max, double shift = 0.0);

}  // namespace wetsep::analysis
