// The solid's band distance (volume/triangle_band.h) against a brute force over every voxel and
// every triangle, with OpenVDB's own closest point on a triangle.
#include <gtest/gtest.h>
#include <openvdb/math/Proximity.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <random>

#include "volume/triangle_band.h"

using namespace scatree;

namespace {

// A bumpy ball of about 600 triangles away from the origin (so leaves have negative coordinates),
// plus a sliver, a triangle with two equal corners, and one that is a single point.
io::Mesh lumpy_ball_and_degenerates() {
  io::Mesh mesh;
  const int rings = 14, segments = 22;
  const Vec3d centre(-13.3, 5.1, -40.7);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> bump(0.85, 1.15);
  for (int r = 0; r <= rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const double theta = kPi * r / rings, phi = 2 * kPi * s / segments;
      const double radius = 2.6 * bump(random);  // in voxels of 0.5: about 10 voxels across
      const Vec3d p = centre + Vec3d(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)) * radius;
      mesh.positions.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
    }
  }
  auto at = [&](int r, int s) { return static_cast<std::uint32_t>(r * segments + (s + segments) % segments); };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      mesh.triangles.push_back({at(r, s), at(r + 1, s), at(r, s + 1)});
      mesh.triangles.push_back({at(r + 1, s), at(r + 1, s + 1), at(r, s + 1)});
    }
  }
  const auto add = [&](Vec3f a, Vec3f b, Vec3f c) {
    const auto n = static_cast<std::uint32_t>(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), {a, b, c});
    mesh.triangles.push_back({n, n + 1, n + 2});
  };
  add(Vec3f(-9.0f, 4.0f, -41.0f), Vec3f(-7.0f, 4.001f, -41.0f), Vec3f(-5.0f, 4.002f, -41.0f));  // a sliver
  add(Vec3f(-12.0f, 9.5f, -39.0f), Vec3f(-12.0f, 9.5f, -39.0f), Vec3f(-11.0f, 10.0f, -38.2f));  // two corners the same
  add(Vec3f(-16.2f, 1.3f, -43.9f), Vec3f(-16.2f, 1.3f, -43.9f), Vec3f(-16.2f, 1.3f, -43.9f));   // a point
  return mesh;
}

// The distance, in voxels, from voxel (i, j, k) to the nearest triangle, in double.
double brute_distance(const io::Mesh& mesh, double voxel_size, const openvdb::Coord& c) {
  const openvdb::Vec3d p(c.x(), c.y(), c.z());
  double best = 1e300;
  for (const io::Triangle& t : mesh.triangles) {
    openvdb::Vec3d v[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3f& q = mesh.positions[t[k]];
      v[k] = openvdb::Vec3d(q.x, q.y, q.z) / voxel_size;
    }
    openvdb::Vec3d uvw;
    const openvdb::Vec3d closest = openvdb::math::closestPointOnTriangleToPoint(v[0], v[1], v[2], p, uvw);
    best = std::min(best, (closest - p).length());
  }
  return best;
}

}  // namespace

TEST(TriangleBand, EveryVoxelWithinTheBandHoldsItsDistanceToTheNearestTriangleAndNoOtherIsActive) {
  openvdb::initialize();
  const io::Mesh mesh = lumpy_ball_and_degenerates();
  const double voxel_size = 0.5;
  const float band = 3.0f;
  const openvdb::FloatGrid::Ptr grid = volume::triangle_band_distance(mesh, voxel_size, band);
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->background(), band);

  openvdb::CoordBBox box;
  for (const Vec3f& p : mesh.positions) box.expand(openvdb::Coord::round(openvdb::Vec3d(p.x, p.y, p.z) / voxel_size));
  box.expand(static_cast<int>(band) + 2);
  const auto accessor = grid->getConstAccessor();
  std::size_t inside = 0, checked = 0, edge = 0;
  for (auto it = box.begin(); it; ++it) {
    const openvdb::Coord c = *it;
    const double expected = brute_distance(mesh, voxel_size, c);
    if (std::fabs(expected - band) < 1e-4) {  // on the band's edge either answer is right
      edge += accessor.isValueOn(c);
      continue;
    }
    ++checked;
    if (expected < band) {
      ++inside;
      ASSERT_TRUE(accessor.isValueOn(c)) << c << " is " << expected << " voxels from the mesh";
      ASSERT_NEAR(accessor.getValue(c), expected, 1e-4) << c;
    } else {
      ASSERT_FALSE(accessor.isValueOn(c)) << c << " is " << expected << " voxels from the mesh";
      ASSERT_EQ(accessor.getValue(c), band) << c;
    }
  }
  EXPECT_EQ(grid->activeVoxelCount(), inside + edge);  // and none outside the box
  EXPECT_GT(inside, 3000u);
  EXPECT_GT(checked, inside);
}

TEST(TriangleBand, TheSameBitsAtOneAndTwoThreads) {
  openvdb::initialize();
  const io::Mesh mesh = lumpy_ball_and_degenerates();
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    return volume::triangle_band_distance(mesh, 0.2, 3.0f);
  };
  const auto one = run(1), two = run(2);
  ASSERT_EQ(one->activeVoxelCount(), two->activeVoxelCount());
  const auto accessor = two->getConstAccessor();
  for (auto it = one->cbeginValueOn(); it; ++it) {
    ASSERT_TRUE(accessor.isValueOn(it.getCoord()));
    const float a = *it, b = accessor.getValue(it.getCoord());
    ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << it.getCoord();
  }
}
