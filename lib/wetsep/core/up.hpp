// "Up": the coordinate axis along which heights are measured and levels are given (stats.csv's
// heights, the free surface and the separating height, a fill region's level, the render's
// views). Up is -gravity when gravity lies along an axis; a tilted gravity (a slope, a body
// force with a component across) keeps the axis nearest -gravity; a case may name it
// (run.up). docs/case_reference.md, "run.up".
//
// Up is always a coordinate axis (+x ... -z), so a height is exactly one coordinate or its
// negation: with up = +z, height(x) is x.z() bit for bit. The case frame (e1, e2, up) is
// right-handed, e1 the first world axis across up, e2 = up x e1 (for up = +z: x, y, z); fills
// and insertion regions are laid out in it, so a case rotated onto another up axis places its
// particles at exactly the rotated positions.
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "wetsep/core/error.hpp"
#include "wetsep/core/types.hpp"

namespace wetsep {

struct UpAxis {
  int axis = 2;  // 0, 1, 2: x, y, z
  int sign = 1;  // +1 or -1

  // The frame (e1, e2, up): frame axis k is world axis frame_axis[k] times frame_sign[k].
  std::array<int, 3> frame_axis() const {
    const int e1 = axis == 0 ? 1 : 0;
    return {e1, 3 - axis - e1, axis};
  }
  std::array<int, 3> frame_sign() const {
    const std::array<int, 3> f = frame_axis();
    // e2 = up x e1 = sign * epsilon(axis, e1, e2) * world axis e2.
    const bool cyclic = (f[2] + 1) % 3 == f[0];
    return {1, sign * (cyclic ? 1 : -1), sign};
  }

  // The coordinate along up (exact: one component, negated for a negative axis).
  double height(const Vec3& x) const { return sign > 0 ? x[axis] : -x[axis]; }
  // The component of a vector along up (gravity: -g.norm() when it points down).
  double along(const Vec3& v) const { return height(v); }
  Vec3 direction() const {
    Vec3 d = Vec3::Zero();
    d[axis] = sign;
    return d;
  }
  // World point -> its coordinates along (e1, e2, up), and back (exact permutations and signs).
  Vec3 to_frame(const Vec3& w) const {
    const std::array<int, 3> a = frame_axis(), s = frame_sign();
    Vec3 f;
    for (int k = 0; k < 3; ++k) f[k] = s[k] > 0 ? w[a[k]] : -w[a[k]];
    return f;
  }
  Vec3 from_frame(const Vec3& f) const {
    const std::array<int, 3> a = frame_axis(), s = frame_sign();
    Vec3 w;
    for (int k = 0; k < 3; ++k) w[a[k]] = s[k] > 0 ? f[k] : -f[k];
    return w;
  }
  // An axis-aligned box in frame coordinates (min and max swap along negative axes).
  Box to_frame(const Box& b) const {
    const Vec3 p = to_frame(b.min), q = to_frame(b.max);
    return {p.cwiseMin(q), p.cwiseMax(q)};
  }
  // "+z", "-y", ...
  std::string name() const { return std::string(sign > 0 ? "+" : "-") + "xyz"[axis]; }
  // The world axis name of frame axis k ("x" for e1 with up = +z).
  char frame_axis_name(int k) const { return "xyz"[frame_axis()[k]]; }
  bool operator==(const UpAxis&) const = default;
};

// The axis nearest -g (the largest |component|; a tie prefers z, then y); no gravity: +z.
inline UpAxis up_from_gravity(const Vec3& g) {
  int a = 2;
  for (int k : {1, 0})
    if (std::abs(g[k]) > std::abs(g[a])) a = k;
  if (g[a] == 0.0) return {};
  return {a, g[a] < 0.0 ? 1 : -1};
}

// "x", "+x", "-x", ... "z", "+z", "-z"; anything else: wetsep::Error.
inline UpAxis up_from_name(const std::string& s) {
  std::string t = s;
  int sign = 1;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
    sign = t[0] == '-' ? -1 : 1;
    t.erase(0, 1);
  }
  if (t.size() != 1 || t[0] < 'x' || t[0] > 'z')
    throw Error("up axis '" + s + "': expected x, y, z, +x, ... or -z");
  return {t[0] - 'x', sign};
}

}  // namespace wetsep
