// Scattering: exact counts, seeds, threads, shells, density and spacing.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "core/error.h"
#include "sampling/scatter.h"
#include "volume/primitives.h"

using namespace scatree;

namespace {

volume::LevelSet ball() {
  volume::GridSpec spec;
  spec.voxel_size = 0.03;
  spec.half_width = 4;
  return volume::make_sphere(Vec3d(0, 2, 0), 1.0, spec);
}

sampling::ScatterSettings with_count(std::uint64_t count) {
  sampling::ScatterSettings s;
  s.count = count;
  return s;
}

}  // namespace

TEST(Scatter, CountsAreExactAndPointsCarryTheirCloudSettings) {
  sampling::ScatterSettings s = with_count(12345);
  s.cloud = {0.3f, 0.05f, -1.0f, 0.25f, 7};
  const io::PointCloud points = sampling::scatter(ball(), s, 5);
  ASSERT_EQ(points.size(), 12345u);
  points.validate();
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_LT(volume::sphere_distance(Vec3d(points.positions[i]), Vec3d(0, 2, 0), 1.0), 0.0);
    ASSERT_EQ(points.influence_radius[i], 0.3f);
    ASSERT_EQ(points.kill_distance[i], 0.05f);
    ASSERT_EQ(points.weight[i], -1.0f);
    ASSERT_EQ(points.leaf_chance[i], 0.25f);
    ASSERT_EQ(points.cloud[i], 7);
  }
}

TEST(Scatter, PointsAreUniform) {
  // Octant counts of a ball's points: a chi-square test of uniformity.
  const io::PointCloud points = sampling::scatter(ball(), with_count(80000), 9);
  int octants[8] = {};
  for (const Vec3f& p : points.positions) octants[(p.x > 0) + 2 * (p.y > 2) + 4 * (p.z > 0)]++;
  double chi2 = 0;
  for (int n : octants) chi2 += std::pow(n - 10000.0, 2) / 10000.0;
  EXPECT_LT(chi2, 24.3) << octants[0] << " " << octants[1] << " " << octants[2] << " " << octants[3] << " " << octants[4] << " " << octants[5] << " " << octants[6] << " " << octants[7];  // p = 0.001 for 7 degrees of freedom
  // Radial distribution: a quarter of a ball's volume lies within radius 0.63.
  int inner = 0;
  for (const Vec3f& p : points.positions) inner += (Vec3d(p) - Vec3d(0, 2, 0)).length() < std::cbrt(0.25);
  EXPECT_NEAR(inner / 80000.0, 0.25, 0.01);
}

TEST(Scatter, SameSeedSameBytesAnyThreadCountOtherSeedOtherPoints) {
  const volume::LevelSet level_set = ball();
  io::PointCloud one, two;
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
    one = sampling::scatter(level_set, with_count(50000), 3);
  }
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
    two = sampling::scatter(level_set, with_count(50000), 3);
  }
  EXPECT_EQ(one.positions, two.positions);
  const io::PointCloud other = sampling::scatter(level_set, with_count(50000), 4);
  std::size_t same = 0;
  for (std::size_t i = 0; i < other.size(); ++i) same += other.positions[i] == one.positions[i];
  EXPECT_EQ(same, 0u);
}

TEST(Scatter, ShellPointsLieWithinTheThicknessUnderTheSurface) {
  sampling::ScatterSettings s = with_count(5000);
  s.mode = sampling::ScatterMode::kSurface;
  s.thickness = 0.06;
  const io::PointCloud points = sampling::scatter(ball(), s, 1);
  ASSERT_EQ(points.size(), 5000u);
  for (const Vec3f& p : points.positions) {
    const double d = volume::sphere_distance(Vec3d(p), Vec3d(0, 2, 0), 1.0);
    ASSERT_LT(d, 1e-3);
    ASSERT_GT(d, -0.06 - 1e-3);
  }
  s.thickness = 1.0;  // deeper than the band
  EXPECT_THROW(sampling::scatter(ball(), s, 1), RuntimeError);
}

TEST(Scatter, DensityGivesPointsPerUnitVolume) {
  sampling::ScatterSettings s;
  s.density = 1000;
  const io::PointCloud points = sampling::scatter(ball(), s, 2);
  EXPECT_NEAR(static_cast<double>(points.size()), 1000 * 4.0 / 3.0 * M_PI, 0.01 * 4189);
}

TEST(Scatter, MinimumSpacingHoldsForEveryPair) {
  sampling::ScatterSettings s = with_count(2000);
  s.min_spacing = 0.08;
  const io::PointCloud points = sampling::scatter(ball(), s, 6);
  ASSERT_EQ(points.size(), 2000u);
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      ASSERT_GE((Vec3d(points.positions[i]) - Vec3d(points.positions[j])).length(), 0.08);
    }
  }
  s.count = 100000;  // cannot fit
  EXPECT_THROW(sampling::scatter(ball(), s, 6), RuntimeError);
}
