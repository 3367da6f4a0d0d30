// The growth engine against its plain reference, across thread counts, on the published ball
// workloads, and on degenerate input.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "core/error.h"
#include "core/random.h"
#include "sca/reference.h"
#include "volume/distance_sampler.h"
#include "volume/primitives.h"

using namespace scatree;

namespace {

class SphereObstacle : public sca::ObstacleField {
 public:
  SphereObstacle(const Vec3d& centre, double radius) {
    volume::GridSpec spec;
    spec.voxel_size = radius / 20;
    sampler_ = std::make_unique<volume::DistanceSampler>(volume::make_sphere(centre, radius, spec));
  }
  double distance(const Vec3d& p) const override { return sampler_->distance(p); }
  Vec3d gradient(const Vec3d& p) const override { return sampler_->gradient(p); }
  double step() const override { return sampler_->voxel_size() / 2; }

 private:
  std::unique_ptr<volume::DistanceSampler> sampler_;
};

io::PointCloud ball_points(std::size_t n, const Vec3d& centre, double radius, std::uint64_t seed, float influence,
                           float kill) {
  io::PointCloud points;
  RandomStream random(seed, "ball");
  while (points.size() < n) {
    const Vec3d q(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
    if (q.length2() > 1) continue;
    points.push_back(Vec3f(centre + q * radius), influence, kill, 1.0f, 0.0f, 0);
  }
  return points;
}

void expect_same_tree(const skeleton::Skeleton& fast, const skeleton::Skeleton& reference, double D,
                      const std::string& what) {
  for (std::size_t i = 0; i < std::min(fast.size(), reference.size()); ++i) {
    ASSERT_EQ(fast.parent[i], reference.parent[i]) << what << ": node " << i << " born " << fast.born[i] << " vs " << reference.born[i];
  }
  ASSERT_EQ(fast.size(), reference.size()) << what;
  ASSERT_EQ(fast.parent, reference.parent) << what;
  EXPECT_EQ(fast.trunk, reference.trunk) << what;
  EXPECT_EQ(fast.tree, reference.tree) << what;
  EXPECT_EQ(fast.born, reference.born) << what;
  EXPECT_EQ(fast.iterations, reference.iterations) << what;
  for (std::size_t i = 0; i < fast.size(); ++i) {
    ASSERT_LE((fast.positions[i] - reference.positions[i]).length(), 1e-6 * D) << what << " node " << i;
  }
  ASSERT_EQ(fast.leaves.size(), reference.leaves.size()) << what;
  for (std::size_t i = 0; i < fast.leaves.size(); ++i) {
    EXPECT_EQ(fast.leaves[i].node, reference.leaves[i].node) << what;
    EXPECT_EQ(fast.leaves[i].type, reference.leaves[i].type) << what;
  }
}

bool same_bytes(const skeleton::Skeleton& a, const skeleton::Skeleton& b) {
  if (a.size() != b.size() || a.leaves.size() != b.leaves.size() || a.parent != b.parent) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.positions[i] != b.positions[i]) return false;
  }
  return true;
}

// One randomized case: a mix of clouds and every rule the engine has.
struct Case {
  io::PointCloud points;
  sca::GrowthSettings settings;
  std::vector<Vec3d> roots;
  std::unique_ptr<SphereObstacle> obstacle;
  std::string description;
};

Case make_case(int index) {
  RandomStream r(static_cast<std::uint64_t>(index), "growth-case");
  Case c;
  // 100 to 3000 points; case 0 has the most.
  const double u = r.uniform();
  const std::size_t total = index == 0 ? 3000 : 100 + static_cast<std::size_t>(2900 * u);
  const int clouds = 1 + static_cast<int>(r.uniform_int(3));
  c.description = "case " + std::to_string(index) + ": " + std::to_string(total) + " points, " + std::to_string(clouds) + " clouds";
  for (int k = 0; k < clouds; ++k) {
    const Vec3d centre(r.uniform(-0.6, 0.6), r.uniform(1.0, 1.8), r.uniform(-0.6, 0.6));
    const double radius = r.uniform(0.3, 0.7);
    const float influence = static_cast<float>(r.uniform(0.15, 0.45));
    const float kill = static_cast<float>(r.uniform(0.03, 0.1));
    io::PointCloud cloud = ball_points(total / clouds, centre, radius, r.next_u64(), influence, kill);
    const bool repels = k > 0 && r.uniform() < 0.3;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      cloud.cloud[i] = k;
      cloud.weight[i] = repels ? -0.5f : static_cast<float>(r.uniform(0.5, 1.5));
      cloud.leaf_chance[i] = static_cast<float>(r.uniform() < 0.5 ? 0.0 : 0.3);
      if (r.uniform() < 0.1) cloud.influence_radius[i] = 0.0f;  // "carries none": the defaults
    }
    c.points.append(cloud);
  }
  sca::GrowthSettings& s = c.settings;
  s.seed = r.next_u64();
  s.segment_length = r.uniform(0.04, 0.09);
  s.influence_radius = 0.3;
  s.kill_distance = 0.06;
  if (r.uniform() < 0.3) {
    s.dynamic_segment = true;
    s.segment_min = s.segment_length * 0.6;
    s.segment_max = s.segment_length * 1.4;
  }
  if (r.uniform() < 0.5) s.bias = Vec3d(r.uniform(-0.2, 0.2), r.uniform(-0.1, 0.3), r.uniform(-0.2, 0.2));
  if (r.uniform() < 0.3) {
    s.dynamic_bias_interval = 1 + static_cast<int>(r.uniform_int(5));
    s.dynamic_bias_magnitude = r.uniform(0.05, 0.3);
  }
  s.trunk = r.uniform() < 0.5;
  s.trunk_wobble = s.trunk && r.uniform() < 0.5 ? r.uniform(0.05, 0.3) : 0.0;
  s.trunk_reach_kills = static_cast<int>(r.uniform_int(20));
  if (r.uniform() < 0.2) s.max_children = 1 + static_cast<int>(r.uniform_int(3));
  s.leaves.per_spawn = 1 + static_cast<int>(r.uniform_int(2));
  s.leaves.types = 1 + static_cast<int>(r.uniform_int(4));
  if (r.uniform() < 0.25) {
    s.clouds.enabled = true;
    s.clouds.max_clouds = 2;
    s.clouds.points_min = 50;
    s.clouds.points_max = 150;
    s.clouds.size_min = 0.3;
    s.clouds.size_max = 0.6;
    s.clouds.inherit = r.uniform() < 0.5;
  }
  const int roots = r.uniform() < 0.3 ? 2 + static_cast<int>(r.uniform_int(3)) : 1;
  for (int k = 0; k < roots; ++k) c.roots.emplace_back(r.uniform(-0.5, 0.5), r.uniform(0.0, 0.5), r.uniform(-0.5, 0.5));
  if (r.uniform() < 0.3) c.obstacle = std::make_unique<SphereObstacle>(Vec3d(0.1, 0.75, 0.0), 0.15);
  c.description += std::string(s.trunk ? ", trunk" : "") + (s.dynamic_segment ? ", dynamic D" : "") +
                   (s.dynamic_bias_interval ? ", dynamic bias" : "") + (c.obstacle ? ", obstacle" : "") +
                   (s.clouds.enabled ? ", self-generating" : "") + ", " + std::to_string(roots) + " roots";
  return c;
}

}  // namespace

TEST(Growth, FastPathMatchesThePlainReferenceOn50RandomizedCases) {
  std::size_t nodes = 0, leaves = 0, spawned_cases = 0;
  for (int index = 0; index < 50; ++index) {
    Case c = make_case(index);
    sca::GrowthInput input;
    input.points = &c.points;
    input.roots = c.roots;
    input.obstacle = c.obstacle.get();
    if (c.obstacle) {
      bool blocked = false;
      for (const Vec3d& root : c.roots) blocked = blocked || !(c.obstacle->distance(root) > 0);
      if (blocked) continue;
    }
    sca::GrowthReport report;
    const skeleton::Skeleton fast = sca::grow(input, c.settings, &report);
    const skeleton::Skeleton reference = test::reference_grow(input, c.settings);
    expect_same_tree(fast, reference, c.settings.segment_length, c.description);
    nodes += fast.size();
    leaves += fast.leaves.size();
    spawned_cases += report.clouds_spawned > 0;
    if (c.obstacle) {
      for (std::size_t i = 0; i < fast.size(); ++i) ASSERT_GT(c.obstacle->distance(fast.positions[i]), 0.0) << c.description;
    }
  }
  // The cases must exercise the engine, not stop at the roots.
  EXPECT_GT(nodes, 50u * 200u);
  EXPECT_GT(leaves, 1000u);
  EXPECT_GT(spawned_cases, 0u);
}

TEST(Growth, OneAndTwoThreadsGiveTheSameBytes) {
  for (int index : {3, 17, 42}) {
    Case c = make_case(index);
    sca::GrowthInput input;
    input.points = &c.points;
    input.roots = c.roots;
    skeleton::Skeleton one, two;
    {
      tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
      one = sca::grow(input, c.settings);
    }
    {
      tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
      two = sca::grow(input, c.settings);
    }
    EXPECT_TRUE(same_bytes(one, two)) << c.description;
  }
  // And on a workload big enough to split across threads many times.
  const io::PointCloud points = ball_points(20000, Vec3d(0, 0, 1.5), 1.0, 5, 0.3f, 0.04f);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0.4)};
  sca::GrowthSettings s;
  s.segment_length = 0.02;
  skeleton::Skeleton one, two;
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
    one = sca::grow(input, s);
  }
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
    two = sca::grow(input, s);
  }
  EXPECT_TRUE(same_bytes(one, two));
}

TEST(Growth, NodeCountsLandInTheBandsOfIndependentImplementations) {
  // Uniform points in a unit ball at (0, 0, 1.5), root (0, 0, 0.4), D 0.02, kill distance 0.04,
  // influence radius 0.3, no trunk, no bias. Three open implementations grew 7.8k-8.2k, 18.9k-19.3k
  // and 39.1k-39.4k nodes; scatree must land within 3% of those bands.
  const struct {
    std::size_t points;
    double low, high;
  } bands[] = {{2000, 7800, 8200}, {10000, 18900, 19300}, {50000, 39100, 39400}};
  for (const auto& band : bands) {
    for (std::uint64_t seed : {1, 2}) {
      const io::PointCloud points = ball_points(band.points, Vec3d(0, 0, 1.5), 1.0, seed, 0.3f, 0.04f);
      sca::GrowthInput input;
      input.points = &points;
      input.roots = {Vec3d(0, 0, 0.4)};
      sca::GrowthSettings s;
      s.segment_length = 0.02;
      s.max_iterations = 100000;
      const double nodes = static_cast<double>(sca::grow(input, s).size());
      EXPECT_GE(nodes, band.low * 0.97) << band.points << " points, seed " << seed;
      EXPECT_LE(nodes, band.high * 1.03) << band.points << " points, seed " << seed;
    }
  }
}

TEST(Growth, DegenerateInput) {
  sca::GrowthSettings s;
  s.segment_length = 0.05;
  sca::GrowthInput input;
  // No points: the roots alone.
  io::PointCloud none;
  input.points = &none;
  input.roots = {Vec3d(0, 0, 0)};
  sca::GrowthReport report;
  EXPECT_EQ(sca::grow(input, s, &report).size(), 1u);
  EXPECT_EQ(report.stop_reason, "every attraction point was reached");

  // Every point out of reach: the trunk grows to them, or growth stops with a warning flag.
  const io::PointCloud far = ball_points(500, Vec3d(0, 3, 0), 0.5, 9, 0.3f, 0.05f);
  input.points = &far;
  s.trunk = false;
  const skeleton::Skeleton stopped = sca::grow(input, s, &report);
  EXPECT_EQ(stopped.size(), 1u);
  EXPECT_TRUE(report.out_of_reach);
  s.trunk = true;
  const skeleton::Skeleton trunk = sca::grow(input, s, &report);
  EXPECT_FALSE(report.out_of_reach);
  EXPECT_GT(trunk.size(), 200u);
  EXPECT_GT(report.killed, 400u);
  EXPECT_EQ(trunk.trunk[1], 1);
  s.trunk = false;

  // Two points symmetric about the root: the attraction vanishes; the child heads for the
  // lower-index point, as the rules say.
  io::PointCloud pair;
  pair.push_back(Vec3f(0.2f, 0, 0), 0.5f, 0.01f, 1, 0, 0);
  pair.push_back(Vec3f(-0.2f, 0, 0), 0.5f, 0.01f, 1, 0, 0);
  input.points = &pair;
  const skeleton::Skeleton symmetric = sca::grow(input, s, &report);
  ASSERT_GE(symmetric.size(), 2u);
  EXPECT_NEAR(symmetric.positions[1].x, 0.05, 1e-12);
  EXPECT_NEAR(symmetric.positions[1].y, 0.0, 1e-12);
  expect_same_tree(symmetric, test::reference_grow(input, s), s.segment_length, "symmetric");

  // Coincident points.
  io::PointCloud twins;
  for (int k = 0; k < 3; ++k) twins.push_back(Vec3f(0, 0.3f, 0), 0.5f, 0.04f, 1, 0, 0);
  input.points = &twins;
  const skeleton::Skeleton merged = sca::grow(input, s, &report);
  merged.validate();
  EXPECT_EQ(report.killed, 3u);
  EXPECT_NEAR(merged.positions.back().y, 0.3, 0.05);

  // A root inside an obstacle.
  SphereObstacle rock(Vec3d(0, 0, 0), 0.5);
  input.obstacle = &rock;
  try {
    sca::grow(input, s);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("root 0 at (0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lies inside the obstacle"), std::string::npos) << e.what();
  }
}

TEST(Growth, ObstaclesAreNeverEnteredNorCrossed) {
  const io::PointCloud points = ball_points(3000, Vec3d(0, 2, 0), 0.8, 4, 0.4f, 0.05f);
  SphereObstacle rock(Vec3d(0, 1.0, 0), 0.35);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0)};
  input.obstacle = &rock;
  sca::GrowthSettings s;
  s.segment_length = 0.04;
  s.trunk = true;
  const skeleton::Skeleton tree = sca::grow(input, s);
  ASSERT_GT(tree.size(), 500u);
  for (std::size_t i = 1; i < tree.size(); ++i) {
    const Vec3d a = tree.positions[static_cast<std::size_t>(tree.parent[i])], b = tree.positions[i];
    for (int k = 0; k <= 20; ++k) {
      // Checked here against the exact sphere, independently of the level set.
      ASSERT_GT((a + (b - a) * (k / 20.0) - Vec3d(0, 1.0, 0)).length(), 0.35 - 0.35 / 20) << "segment " << i;
    }
  }
}
