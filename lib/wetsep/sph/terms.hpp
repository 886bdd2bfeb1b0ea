// The terms of the fluid's pair loop, as a set (the pair loop's template argument, pair_terms.hpp).
#pragma once

namespace wetsep::sph {

// The terms a pair loop evaluates: all of them in a step; in the profile of the pair loop by
// term (FluidSystem::profile_passes, `wetsep bench --passes`) the neighbour walk alone (none:
// the lanes' distances are summed so that the walk is not optimised away), then the terms added
// one after the other in this order.
namespace terms {
constexpr unsigned kContinuity = 1u, kPressure = 2u, kViscous = 4u, kArtificial = 8u;
constexpr unsigned kDiffusion = 16u;
constexpr unsigned kAll = kContinuity | kPressure | kViscous | kArtificial | kDiffusion;
// The profile's levels: none, then each term added.
constexpr unsigned kLevels[6] = {0u,
                                 kContinuity,
                                 kContinuity | kPressure,
                                 kContinuity | kPressure | kViscous,
                                 kContinuity | kPressure | kViscous | kArtificial,
                                 kAll};
}  // namespace terms

}  // namespace wetsep::sph
