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
#include "support/ball_points.h"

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

using test::ball_points;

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

sca::GrowthInput input_of(const Case& c) {
  sca::GrowthInput input;
  input.points = &c.points;
  input.roots = c.roots;
  input.obstacle = c.obstacle.get();
  return input;
}

bool roots_clear(const Case& c) {
  if (!c.obstacle) return true;
  for (const Vec3d& root : c.roots) {
    if (!(c.obstacle->distance(root) > 0)) return false;
  }
  return true;
}

// The tree grown on at most `threads` threads.
skeleton::Skeleton grow_on(int threads, const sca::GrowthInput& input, const sca::GrowthSettings& s) {
  tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
  return sca::grow(input, s);
}

}  // namespace

TEST(Growth, FastPathMatchesThePlainReferenceOn50RandomizedCases) {
  std::size_t nodes = 0, leaves = 0, spawned_cases = 0;
  for (int index = 0; index < 50; ++index) {
    Case c = make_case(index);
    if (!roots_clear(c)) continue;
    const sca::GrowthInput input = input_of(c);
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
    const skeleton::Skeleton one = grow_on(1, input, c.settings), two = grow_on(2, input, c.settings);
    EXPECT_TRUE(same_bytes(one, two)) << c.description;
  }
  // And on a workload big enough to split across threads many times.
  const io::PointCloud points = ball_points(20000, Vec3d(0, 0, 1.5), 1.0, 5, 0.3f, 0.04f);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0.4)};
  sca::GrowthSettings s;
  s.segment_length = 0.02;
  const skeleton::Skeleton one = grow_on(1, input, s), two = grow_on(2, input, s);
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

namespace {

// One of the randomized cases with the rules of the thesis's Table 5 turned on: case `index` % 4
// holds a branching angle (0), an order limit (1), targets (2), or all three (3). The trunk is on,
// so that every case grows.
Case make_case_with_new_rules(int index) {
  Case c = make_case(1000 + index);
  RandomStream r(static_cast<std::uint64_t>(index), "growth-case-new-rules");
  sca::GrowthSettings& s = c.settings;
  if (!s.trunk) c.description += ", trunk";
  s.trunk = true;
  const int kind = index % 4;
  if (kind == 0 || kind == 3) {
    s.branch_angle_min = r.uniform() < 0.7 ? r.uniform(10.0, 40.0) : 0.0;
    s.branch_angle_max = r.uniform(std::max(s.branch_angle_min, 30.0), 90.0);
    c.description += ", branch angles [" + std::to_string(s.branch_angle_min) + ", " + std::to_string(s.branch_angle_max) + "]";
  }
  if (kind == 1 || kind == 3) {
    s.max_order = 1 + static_cast<int>(r.uniform_int(3));
    c.description += ", max order " + std::to_string(s.max_order);
  }
  if (kind == 2 || kind == 3) {
    // Every other point of each cloud (cloud 0's, so that something grows) and every point of the
    // later clouds: a tree of the forest, or an order range.
    const auto trees = static_cast<std::uint64_t>(c.roots.size());
    std::int32_t clouds = 0;
    for (std::int32_t id : c.points.cloud) clouds = std::max(clouds, id + 1);
    for (std::int32_t k = 0; k < clouds; ++k) {
      const bool by_tree = trees > 1 && r.uniform() < 0.5;
      const std::int32_t tree = by_tree ? static_cast<std::int32_t>(r.uniform_int(trees)) : io::kAnyTree;
      const std::int32_t low = by_tree ? 0 : 1 + static_cast<std::int32_t>(r.uniform_int(2));
      const std::int32_t high = !by_tree && r.uniform() < 0.5 ? low + static_cast<std::int32_t>(r.uniform_int(3)) : io::kAnyOrder;
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        if (c.points.cloud[i] != k || (k == 0 && i % 2 == 0)) continue;
        c.points.target_tree[i] = tree;
        c.points.target_order_min[i] = low;
        c.points.target_order_max[i] = high;
      }
      c.description += ", cloud " + std::to_string(k) + " targets tree " + std::to_string(tree) + " orders [" +
                       std::to_string(low) + ", " + std::to_string(high) + "]";
    }
  }
  return c;
}

double angle_degrees(const Vec3d& a, const Vec3d& b) {
  return std::acos(std::clamp((a ^ b) / (a.length() * b.length()), -1.0, 1.0)) * 180.0 / kPi;
}

}  // namespace

TEST(Growth, FastPathMatchesThePlainReferenceWithBranchAnglesOrdersAndTargets) {
  int changed = 0, cases = 0;
  for (int index = 0; index < 24; ++index) {
    Case c = make_case_with_new_rules(index);
    if (!roots_clear(c)) continue;
    const sca::GrowthInput input = input_of(c);
    const skeleton::Skeleton fast = sca::grow(input, c.settings);
    const skeleton::Skeleton reference = test::reference_grow(input, c.settings);
    expect_same_tree(fast, reference, c.settings.segment_length, c.description);
    // The skeleton's orders (add_node's) are those the reference counts itself.
    EXPECT_EQ(fast.order, reference.order) << c.description;
    if (c.settings.max_order > 0) {
      for (std::int32_t o : fast.order) ASSERT_LE(o, c.settings.max_order) << c.description;
    }
    // The rules must change the tree, or this test checks nothing new.
    Case plain = make_case(1000 + index);
    plain.settings.trunk = true;
    const skeleton::Skeleton before = sca::grow(input_of(plain), plain.settings);
    changed += !same_bytes(before, fast);
    ++cases;
  }
  EXPECT_GT(cases, 18);
  EXPECT_GT(changed, cases * 3 / 4);
}

TEST(Growth, NewRulesGiveTheSameBytesOnOneAndTwoThreads) {
  for (int index : {3, 7, 11}) {  // all three rules at once
    Case c = make_case_with_new_rules(index);
    const sca::GrowthInput input = input_of(c);
    const skeleton::Skeleton one = grow_on(1, input, c.settings), two = grow_on(2, input, c.settings);
    EXPECT_TRUE(same_bytes(one, two)) << c.description;
  }
}

TEST(BranchAngle, BendsOntoTheNearerBoundInThePlaneOfBothDirections) {
  sca::GrowthSettings s;
  s.branch_angle_min = 30;
  s.branch_angle_max = 60;
  const Vec3d axis(0, 1, 0);
  // Inside the range: untouched, bit for bit.
  const Vec3d inside = Vec3d(std::sin(radians(45)), std::cos(radians(45)), 0);
  EXPECT_EQ(sca::rules::limit_branch_angle(inside, axis, s), inside);
  // Too wide (80 degrees) and too narrow (10 degrees), in the plane of Y and (1, 0, 1).
  const Vec3d side = Vec3d(1, 0, 1).normalized();
  for (const auto& [from, to] : {std::pair{80.0, 60.0}, std::pair{10.0, 30.0}, std::pair{180.0, 60.0}}) {
    const Vec3d d = axis * std::cos(radians(from)) + side * std::sin(radians(from));
    const Vec3d bent = sca::rules::limit_branch_angle(d.normalized(), axis, s);
    EXPECT_NEAR(bent.length(), 1.0, 1e-12);
    EXPECT_NEAR(angle_degrees(bent, axis), to, 1e-9) << from;
    if (from < 180) {
      EXPECT_NEAR(bent ^ (axis % side), 0.0, 1e-12) << "left the plane, from " << from;
    }
  }
  // Along and against the axis: bent towards axis x X.
  const Vec3d towards = (axis % Vec3d(1, 0, 0)).normalized();
  for (const Vec3d& d : {axis, -axis}) {
    const Vec3d bent = sca::rules::limit_branch_angle(d, axis, s);
    EXPECT_NEAR(angle_degrees(bent, axis), d.y > 0 ? 30.0 : 60.0, 1e-9);
    EXPECT_NEAR(angle_degrees(bent - axis * (bent ^ axis), towards), 0.0, 1e-6);
  }
  // An axis near X takes axis x Y.
  const Vec3d x_axis(1, 0, 0);
  const Vec3d bent = sca::rules::limit_branch_angle(x_axis, x_axis, s);
  EXPECT_NEAR(angle_degrees(bent - x_axis * (bent ^ x_axis), x_axis % Vec3d(0, 1, 0)), 0.0, 1e-6);
}

TEST(BranchAngle, EveryBranchLeavesItsParentSegmentWithinTheRange) {
  const io::PointCloud points = ball_points(4000, Vec3d(0, 1.6, 0), 0.8, 21, 0.3f, 0.04f);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0)};
  sca::GrowthSettings s;
  s.segment_length = 0.04;
  s.trunk = true;
  auto branch_angles = [&](const skeleton::Skeleton& tree) {
    std::vector<double> angles;
    const auto kids = tree.children();
    for (std::size_t v = 0; v < tree.size(); ++v) {
      const std::int32_t up = tree.parent[v];
      if (up < 0) continue;
      const Vec3d axis = tree.positions[v] - tree.positions[static_cast<std::size_t>(up)];
      for (std::size_t k = 1; k < kids[v].size(); ++k) {
        angles.push_back(angle_degrees(tree.positions[static_cast<std::size_t>(kids[v][k])] - tree.positions[v], axis));
      }
    }
    return angles;
  };
  const std::vector<double> free = branch_angles(sca::grow(input, s));
  s.branch_angle_min = 35;
  s.branch_angle_max = 55;
  const skeleton::Skeleton held = sca::grow(input, s);
  const std::vector<double> angles = branch_angles(held);
  ASSERT_GT(free.size(), 50u);
  ASSERT_GT(angles.size(), 50u);
  // Without the rule, branches leave at all sorts of angles; with it, every one within [35, 55].
  EXPECT_GT(std::count_if(free.begin(), free.end(), [](double a) { return a < 35 || a > 55; }), 20);
  for (double a : angles) {
    EXPECT_GE(a, 35 - 1e-6);
    EXPECT_LE(a, 55 + 1e-6);
  }
  // The first children (the axes) are free: most bend by less than 35 degrees.
  EXPECT_GT(held.size(), 500u);
  std::size_t straight = 0, first_children = 0;
  const auto kids = held.children();
  for (std::size_t v = 1; v < held.size(); ++v) {
    if (kids[v].empty()) continue;
    const Vec3d axis = held.positions[v] - held.positions[static_cast<std::size_t>(held.parent[v])];
    ++first_children;
    straight += angle_degrees(held.positions[static_cast<std::size_t>(kids[v][0])] - held.positions[v], axis) < 35;
  }
  EXPECT_GT(straight, first_children / 2);
  // [0, 180] is off: exactly today's tree.
  s.branch_angle_min = 0;
  s.branch_angle_max = 180;
  EXPECT_EQ(branch_angles(sca::grow(input, s)), free);
}

TEST(BranchOrder, TheFirstChildKeepsItsParentsOrderAndMaxOrderCapsIt) {
  const io::PointCloud points = ball_points(4000, Vec3d(0, 1.6, 0), 0.8, 22, 0.3f, 0.04f);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0)};
  sca::GrowthSettings s;
  s.segment_length = 0.04;
  s.trunk = true;
  const skeleton::Skeleton free = sca::grow(input, s);
  const auto top = *std::max_element(free.order.begin(), free.order.end());
  EXPECT_GE(top, 4);
  // The rule, counted here from the parents alone.
  const auto kids = free.children();
  for (std::size_t v = 0; v < free.size(); ++v) {
    for (std::size_t k = 0; k < kids[v].size(); ++k) {
      EXPECT_EQ(free.order[static_cast<std::size_t>(kids[v][k])], free.order[v] + (k == 0 ? 0 : 1));
    }
  }
  EXPECT_EQ(free.order, skeleton::branch_orders(free.parent));
  for (int limit : {1, 2}) {
    s.max_order = limit;
    const skeleton::Skeleton capped = sca::grow(input, s);
    EXPECT_EQ(*std::max_element(capped.order.begin(), capped.order.end()), limit);
    EXPECT_LT(capped.size(), free.size());
    EXPECT_EQ(capped.order, skeleton::branch_orders(capped.parent));
  }
  s.max_order = 0;
  EXPECT_TRUE(same_bytes(sca::grow(input, s), free));
}

TEST(Targets, OneCloudFeedsTreeOneAloneAndAnotherOnlyTwigsOfOrderTwoAndMore) {
  // Two roots, a crown above each, both crowns feeding tree 1 alone: tree 0 sees neither, and
  // tree 1 grows across into the crown over tree 0's root. A third cloud, round tree 1's crown and
  // with leaves, attracts only nodes of order >= 2 (of either tree).
  io::PointCloud points = ball_points(1500, Vec3d(-0.6, 1.5, 0), 0.5, 23, 0.3f, 0.04f);
  io::PointCloud feed = ball_points(1500, Vec3d(0.6, 1.5, 0), 0.5, 25, 0.3f, 0.04f);
  for (std::size_t i = 0; i < feed.size(); ++i) feed.cloud[i] = 1;
  points.append(feed);
  for (std::size_t i = 0; i < points.size(); ++i) points.target_tree[i] = 1;
  io::PointCloud twigs = ball_points(1500, Vec3d(0.6, 1.5, 0), 0.7, 24, 0.3f, 0.04f);
  for (std::size_t i = 0; i < twigs.size(); ++i) {
    twigs.cloud[i] = 2;
    twigs.leaf_chance[i] = 1.0f;
    twigs.target_order_min[i] = 2;
  }
  points.append(twigs);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(-0.6, 0, 0), Vec3d(0.6, 0, 0)};
  sca::GrowthSettings s;
  s.segment_length = 0.04;
  s.trunk = true;
  s.trunk_reach_kills = 20;
  const skeleton::Skeleton tree = sca::grow(input, s);
  expect_same_tree(tree, test::reference_grow(input, s), s.segment_length, "targets");
  EXPECT_EQ(std::count(tree.tree.begin(), tree.tree.end(), 0), 1);
  double leftmost = 0;
  for (std::size_t v = 0; v < tree.size(); ++v) leftmost = std::min(leftmost, tree.positions[v].x);
  EXPECT_LT(leftmost, -0.9);
  // Leaves come only from the twig cloud's points, killed only by nodes of order >= 2.
  ASSERT_GT(tree.leaves.size(), 100u);
  for (const skeleton::LeafSpot& leaf : tree.leaves) ASSERT_GE(tree.order[static_cast<std::size_t>(leaf.node)], 2);
  // Without targets, tree 0 grows a crown of its own.
  for (std::size_t i = 0; i < points.size(); ++i) points.target_tree[i] = -1, points.target_order_min[i] = 0;
  const skeleton::Skeleton open = sca::grow(input, s);
  EXPECT_GT(std::count(open.tree.begin(), open.tree.end(), 0), 100);
}

namespace {

// One of the randomized cases with layering (case `index` % 3 == 0), suckers (1) or both (2). The
// ground for layering lies inside the clouds (their centres are at heights 1 to 1.8), so branches
// that hang from above reach it and root among the points below; suckers start on the ground round
// the roots, and a low cloud beside the first root gives them something to compete for.
Case make_case_with_layering_and_suckers(int index) {
  Case c = make_case(2000 + index);
  RandomStream r(static_cast<std::uint64_t>(index), "growth-case-layering-suckers");
  sca::GrowthSettings& s = c.settings;
  if (!s.trunk) c.description += ", trunk";
  s.trunk = true;
  const int kind = index % 3;
  if (kind == 0 || kind == 2) {
    s.layering = true;
    s.layering_ground_y = r.uniform(0.8, 1.4);
    s.layering_min_depth = 2 + static_cast<int>(r.uniform_int(14));
    if (r.uniform() < 0.5) s.bias.y -= r.uniform(0.1, 0.4);  // hanging branches
    c.description += ", layering at y " + std::to_string(s.layering_ground_y) + " from depth " +
                     std::to_string(s.layering_min_depth) + ", bias y " + std::to_string(s.bias.y);
  }
  if (kind == 1 || kind == 2) {
    s.sucker_start = 1 + static_cast<int>(r.uniform_int(20));
    s.sucker_interval = r.uniform() < 0.4 ? 0 : 1 + static_cast<int>(r.uniform_int(12));
    s.sucker_count = 1 + static_cast<int>(r.uniform_int(3));
    s.sucker_radius = r.uniform(0.2, 0.6);
    if (r.uniform() < 0.5) s.trunk_reach_kills = 200 + static_cast<int>(r.uniform_int(400));  // trunk suckers
    io::PointCloud low = ball_points(400, c.roots[0] + Vec3d(0.4, 0.3, 0), 0.3, r.next_u64(), 0.3f, 0.05f);
    for (std::size_t i = 0; i < low.size(); ++i) low.cloud[i] = 7;
    c.points.append(low);
    c.description += ", suckers from " + std::to_string(s.sucker_start) + " every " + std::to_string(s.sucker_interval) +
                     ", " + std::to_string(s.sucker_count) + " within " + std::to_string(s.sucker_radius) +
                     ", trunk reach kills " + std::to_string(s.trunk_reach_kills);
  }
  return c;
}

// The nodes that descend from a sucker (a child of a root standing on the root's plane), or -1.
std::vector<std::int32_t> sucker_of(const skeleton::Skeleton& tree) {
  std::vector<std::int32_t> from(tree.size(), -1);
  for (std::size_t v = 0; v < tree.size(); ++v) {
    const std::int32_t up = tree.parent[v];
    if (up < 0) continue;
    const auto u = static_cast<std::size_t>(up);
    if (tree.parent[u] < 0 && tree.positions[v].y == tree.positions[u].y) {
      from[v] = static_cast<std::int32_t>(v);
    } else {
      from[v] = from[u];
    }
  }
  return from;
}

// Uniform points in a tube of `radius` round the quarter circle from (centre.x, centre.y + arc,
// 0) over to (centre.x + arc, centre.y, 0): a path that leads a branch from the crown down.
io::PointCloud arc_points(std::size_t n, const Vec3d& centre, double arc, double radius, std::uint64_t seed) {
  io::PointCloud points;
  RandomStream random(seed, "arc");
  while (points.size() < n) {
    const double t = random.uniform(0, kPi / 2);
    const Vec3d q(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
    if (q.length2() > 1) continue;
    const Vec3d on = centre + Vec3d(arc * std::sin(t), arc * std::cos(t), 0);
    points.push_back(Vec3f(on + q * radius), 0.25f, 0.04f, 1.0f, 1.0f, 1);
  }
  return points;
}

}  // namespace

TEST(Growth, FastPathMatchesThePlainReferenceWithLayeringAndSuckers) {
  int cases = 0, changed = 0, layered_cases = 0, sucker_cases = 0, growing_suckers = 0;
  for (int index = 0; index < 24; ++index) {
    Case c = make_case_with_layering_and_suckers(index);
    if (!roots_clear(c)) continue;
    const sca::GrowthInput input = input_of(c);
    sca::GrowthReport report;
    const skeleton::Skeleton fast = sca::grow(input, c.settings, &report);
    const skeleton::Skeleton reference = test::reference_grow(input, c.settings);
    expect_same_tree(fast, reference, c.settings.segment_length, c.description);
    EXPECT_EQ(fast.order, reference.order) << c.description;
    EXPECT_EQ(fast.trees, reference.trees) << c.description;
    EXPECT_EQ(fast.trees, static_cast<std::int32_t>(c.roots.size()) + report.layered) << c.description;
    fast.validate();
    layered_cases += report.layered > 0;
    if (c.settings.sucker_start > 0 && report.iterations >= c.settings.sucker_start) {
      sucker_cases += report.suckers > 0;
      const std::vector<std::int32_t> from = sucker_of(fast);
      growing_suckers += std::count_if(from.begin(), from.end(), [&](std::int32_t s) { return s >= 0; }) > report.suckers;
    }
    // The rules must change the tree, or this test checks nothing new.
    Case plain = make_case(2000 + index);
    plain.settings.trunk = true;
    changed += !same_bytes(sca::grow(input_of(plain), plain.settings), fast);
    ++cases;
  }
  EXPECT_GT(cases, 18);
  EXPECT_GT(changed, cases * 3 / 4);
  EXPECT_GE(layered_cases, 8);     // of the 16 cases with layering
  EXPECT_GE(sucker_cases, 12);     // of the 16 with suckers
  EXPECT_GE(growing_suckers, 6);   // suckers that grew on
}

TEST(Growth, LayeringAndSuckersGiveTheSameBytesOnOneAndTwoThreads) {
  for (int index : {2, 5, 8}) {  // both rules at once
    Case c = make_case_with_layering_and_suckers(index);
    const sca::GrowthInput input = input_of(c);
    const skeleton::Skeleton one = grow_on(1, input, c.settings), two = grow_on(2, input, c.settings);
    EXPECT_TRUE(same_bytes(one, two)) << c.description;
    EXPECT_EQ(one.tree, two.tree) << c.description;
  }
}

TEST(Layering, ABranchThatReachesTheGroundRootsThereAndANewTreeGrows) {
  // A crown, and an arc of points that leads a branch from its side down past the ground (y = 0)
  // at x = 1.4; above the landing, a cloud for the new tree to grow into. Every point makes a leaf
  // where it dies, so the leaves tell which nodes killed.
  io::PointCloud points = ball_points(1500, Vec3d(0, 1.6, 0), 0.5, 31, 0.3f, 0.04f);
  for (std::size_t i = 0; i < points.size(); ++i) points.leaf_chance[i] = 1.0f;
  points.append(arc_points(600, Vec3d(0, -0.2, 0), 1.6, 0.12, 32));
  io::PointCloud landing = ball_points(600, Vec3d(1.6, 0.5, 0), 0.3, 33, 0.3f, 0.04f);
  for (std::size_t i = 0; i < landing.size(); ++i) landing.cloud[i] = 2, landing.leaf_chance[i] = 1.0f, landing.target_tree[i] = 1;
  points.append(landing);
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0)};
  sca::GrowthSettings s;
  s.segment_length = 0.04;
  s.trunk = true;
  s.trunk_reach_kills = 10;
  const skeleton::Skeleton plain = sca::grow(input, s);
  s.layering = true;
  s.layering_ground_y = 0.0;
  s.layering_min_depth = 20;
  sca::GrowthReport report;
  const skeleton::Skeleton tree = sca::grow(input, s, &report);
  expect_same_tree(tree, test::reference_grow(input, s), s.segment_length, "layering");
  tree.validate();
  // Without layering, the arc's branch goes on below the ground, and there is one tree.
  EXPECT_EQ(plain.trees, 1);
  EXPECT_LT(std::min_element(plain.positions.begin(), plain.positions.end(),
                             [](const Vec3d& a, const Vec3d& b) { return a.y < b.y; })->y, -0.05);
  ASSERT_GE(report.layered, 1);
  EXPECT_EQ(tree.trees, 1 + report.layered);
  const auto kids = tree.children();
  std::vector<std::size_t> sizes(static_cast<std::size_t>(tree.trees), 0);
  for (std::int32_t id : tree.tree) sizes[static_cast<std::size_t>(id)]++;
  std::int32_t next_id = 1;
  for (std::size_t v = 1; v < tree.size(); ++v) {
    if (tree.parent[v] >= 0) continue;
    // A new root: the next tree id in node order, on the ground, born with the tip just before it.
    EXPECT_EQ(tree.tree[v], next_id++);
    EXPECT_EQ(tree.positions[v].y, 0.0);
    EXPECT_EQ(tree.order[v], 0);
    const std::size_t tip = v - 1;
    EXPECT_EQ(tree.positions[tip].x, tree.positions[v].x);
    EXPECT_EQ(tree.positions[tip].z, tree.positions[v].z);
    EXPECT_LE(tree.positions[tip].y, 0.0);
    EXPECT_EQ(tree.born[tip], tree.born[v]);
    ASSERT_GE(tree.parent[tip], 0);
    EXPECT_GT(tree.positions[static_cast<std::size_t>(tree.parent[tip])].y, 0.0);
    EXPECT_GE(tree.depth[tip], s.layering_min_depth);
    EXPECT_LT(tree.tree[tip], tree.tree[v]);
    // The rooted tip stops: no child, and it kills nothing.
    EXPECT_TRUE(kids[tip].empty());
    for (const skeleton::LeafSpot& leaf : tree.leaves) EXPECT_NE(leaf.node, static_cast<std::int32_t>(tip));
  }
  // The first layered tree lands under the arc's end, and grows up into the cloud above it.
  std::size_t first_root = 1;
  while (tree.parent[first_root] >= 0) ++first_root;
  EXPECT_GT(tree.positions[first_root].x, 1.2);
  EXPECT_GT(sizes[1], 50u);
  double top = -1;
  for (std::size_t v = 0; v < tree.size(); ++v) {
    if (tree.tree[v] == 1) top = std::max(top, tree.positions[v].y);
  }
  EXPECT_GT(top, 0.5);
}

TEST(Suckers, StartAfterTheirIterationRoundTheRootAndTakePoints) {
  // A thin column of points leads the tree up to a crown; a low cloud beside the column's foot is
  // what the suckers and the column's branches compete for. Every point makes a leaf where it dies.
  io::PointCloud points = ball_points(2500, Vec3d(0, 1.6, 0), 0.6, 41, 0.3f, 0.04f);
  RandomStream random(43, "column");
  for (int k = 0; k < 300; ++k) {
    const double a = random.uniform(0, 2 * kPi), r = 0.05 * std::sqrt(random.uniform());
    points.push_back(Vec3f(Vec3d(r * std::cos(a), random.uniform(0.02, 1.1), r * std::sin(a))), 0.3f, 0.04f, 1.0f, 0.0f, 1);
  }
  io::PointCloud low = ball_points(800, Vec3d(0.35, 0.35, 0), 0.3, 42, 0.3f, 0.04f);
  for (std::size_t i = 0; i < low.size(); ++i) low.cloud[i] = 2;
  points.append(low);
  for (std::size_t i = 0; i < points.size(); ++i) points.leaf_chance[i] = 1.0f;
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0)};
  sca::GrowthSettings s;
  s.segment_length = 0.04;
  sca::GrowthReport plain_report;
  const skeleton::Skeleton plain = sca::grow(input, s, &plain_report);
  s.sucker_start = 8;
  s.sucker_interval = 6;
  s.sucker_count = 3;
  s.sucker_radius = 0.5;
  sca::GrowthReport report;
  const skeleton::Skeleton tree = sca::grow(input, s, &report);
  expect_same_tree(tree, test::reference_grow(input, s), s.segment_length, "suckers");
  ASSERT_GT(report.iterations, 40);
  // Before the start the tree is the one grown without suckers, node for node.
  std::size_t before = 0;
  while (before < tree.size() && tree.born[before] < s.sucker_start) ++before;
  ASSERT_GT(before, 5u);
  for (std::size_t v = 0; v < before; ++v) {
    ASSERT_EQ(tree.parent[v], plain.parent[v]);
    ASSERT_EQ(tree.positions[v], plain.positions[v]);
  }
  // The suckers: 3 at iterations 8, 14, 20, ..., each a child of the root, on the root's plane
  // within 0.3 of it, of order 1 and of the root's tree.
  const Vec3d root = input.roots[0];
  const std::vector<std::int32_t> from = sucker_of(tree);
  int suckers = 0;
  for (std::size_t v = 1; v < tree.size(); ++v) {
    if (from[v] != static_cast<std::int32_t>(v)) continue;
    ++suckers;
    EXPECT_EQ(tree.parent[v], 0);
    EXPECT_GE(tree.born[v], s.sucker_start);
    EXPECT_EQ((tree.born[v] - s.sucker_start) % s.sucker_interval, 0) << "born " << tree.born[v];
    EXPECT_EQ(tree.positions[v].y, root.y);
    EXPECT_LE(std::hypot(tree.positions[v].x - root.x, tree.positions[v].z - root.z), s.sucker_radius);
    EXPECT_EQ(tree.order[v], 1);
    EXPECT_EQ(tree.tree[v], 0);
  }
  const int events = (report.iterations - s.sucker_start) / s.sucker_interval + 1;
  EXPECT_EQ(suckers, 3 * events);
  EXPECT_EQ(report.suckers, suckers);
  // They spread round the root, not in one spot.
  double spread = 0;
  for (std::size_t v = 1; v < tree.size(); ++v) {
    if (from[v] == static_cast<std::int32_t>(v)) spread = std::max(spread, (tree.positions[v] - root).length());
  }
  EXPECT_GT(spread, 0.25);
  // Competition: suckers grow, and kill points (their leaves) that the tree without them took.
  std::size_t sucker_nodes = 0, sucker_leaves = 0, tree_leaves = 0;
  for (std::size_t v = 0; v < tree.size(); ++v) sucker_nodes += from[v] >= 0;
  for (const skeleton::LeafSpot& leaf : tree.leaves) {
    (from[static_cast<std::size_t>(leaf.node)] >= 0 ? sucker_leaves : tree_leaves)++;
  }
  EXPECT_GT(sucker_nodes, 100u + static_cast<std::size_t>(suckers));
  EXPECT_GT(sucker_leaves, 100u);
  EXPECT_LT(tree_leaves + 100, plain.leaves.size());
  // Off by default: the same bytes as before.
  s.sucker_start = 0;
  EXPECT_TRUE(same_bytes(sca::grow(input, s), plain));
}
