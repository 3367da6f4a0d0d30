// A tree grown from one root: the growth many tests and benchmarks start from.
#pragma once

#include "core/math.h"
#include "io/points.h"
#include "sca/growth.h"

namespace scatree::test {

inline skeleton::Skeleton grow_from(const io::PointCloud& points, const Vec3d& root, const sca::GrowthSettings& settings) {
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {root};
  return sca::grow(input, settings);
}

}  // namespace scatree::test
