// Closest point on a triangle, with the feature it lies on (face, edge or vertex).
// Ericson, Real-Time Collision Detection (2005), sec. 5.1.5, by Voronoi regions.
#pragma once

#include "wetsep/core/types.hpp"

namespace wetsep {

// Which feature of triangle (a, b, c) holds the closest point. Edges are numbered by their
// opposite vertex: edge 0 = bc, edge 1 = ca, edge 2 = ab; vertices 0 = a, 1 = b, 2 = c.
struct ClosestFeature {
  enum class Kind { face, edge, vertex };
  // No default member values: closest_point_on_triangle() always sets both, and hot loops keep
  // arrays of these uninitialised.
  Kind kind;
  int index;  // edge or vertex number as above
};

inline Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                      ClosestFeature& feature) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    feature = {ClosestFeature::Kind::vertex, 0};
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    feature = {ClosestFeature::Kind::vertex, 1};
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    feature = {ClosestFeature::Kind::edge, 2};
    return a + (d1 / (d1 - d3)) * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    feature = {ClosestFeature::Kind::vertex, 2};
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    feature = {ClosestFeature::Kind::edge, 1};
    return a + (d2 / (d2 - d6)) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    feature = {ClosestFeature::Kind::edge, 0};
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  feature = {ClosestFeature::Kind::face, 0};
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace wetsep
