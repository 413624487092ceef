#pragma once
// Basic numeric types shared by every solver. Units are SI throughout: metres,
// kilograms, seconds, newtons.
#include <Eigen/Core>

namespace clothcmp {

using Vec3 = Eigen::Vector3d;

}  // namespace clothcmp
