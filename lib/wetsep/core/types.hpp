// Basic numeric types shared by every part of wetsep.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <array>
#include <cstdint>

namespace wetsep {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Axis-aligned box, used for regions (insertion, removal, domain).
struct Box {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  bool contains(const Vec3& p) const {
    return p.x() >= min.x() && p.y() >= min.y() && p.z() >= min.z() && p.x() <= max.x() &&
           p.y() <= max.y() && p.z() <= max.z();
  }
  Vec3 size() const { return max - min; }
};

constexpr double kPi = 3.14159265358979323846;

}  // namespace wetsep
