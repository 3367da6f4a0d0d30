// Attraction points drawn uniformly in a ball, the growth workload of many tests and benchmarks.
#pragma once

#include <cstdint>

#include "core/math.h"
#include "core/random.h"
#include "io/points.h"

namespace scatree::test {

// `n` points uniform in the ball (centre, radius), by rejection from the cube, drawn from the
// keyed stream (seed, stream); each with the given influence radius, kill distance and leaf
// chance, weight 1 and cloud 0.
inline io::PointCloud ball_points(std::size_t n, const Vec3d& centre, double radius, std::uint64_t seed, float influence,
                                  float kill, float leaf_chance = 0.0f, const char* stream = "ball") {
  io::PointCloud points;
  points.reserve(n);
  RandomStream random(seed, stream);
  while (points.size() < n) {
    const Vec3d q(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
    if (q.length2() > 1) continue;
    points.push_back(Vec3f(centre + q * radius), influence, kill, 1.0f, leaf_chance, 0);
  }
  return points;
}

}  // namespace scatree::test
