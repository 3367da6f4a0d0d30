// Skeleton smoothing, pruning and files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/binary.h"
#include "core/error.h"
#include "core/random.h"
#include "io/point_files.h"
#include "io/skeleton_files.h"
#include "sca/growth.h"
#include "skeleton/skeleton.h"
#include "support/support.h"

using namespace scatree;

namespace {

// A zig-zag line up the Y axis with one short twig and one long branch.
skeleton::Skeleton zigzag() {
  skeleton::Skeleton s;
  s.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  for (int i = 1; i <= 10; ++i) s.add_node(Vec3d(i % 2 ? 0.1 : -0.1, i * 0.2, 0), i - 1, false, 0, i);
  s.add_node(Vec3d(0.3, 1.0, 0), 5, false, 0, 6);   // a twig of length ~0.2 off node 5
  s.add_node(Vec3d(0.0, 1.2, 0.5), 6, false, 0, 7);  // a branch off node 6...
  s.add_node(Vec3d(0.0, 1.2, 1.0), 12, false, 0, 8);  // ...of length ~1
  s.leaves.push_back({11, Vec3f(0.3f, 1.0f, 0), {0, 0, 0, 1}, 1.0f, 0});
  s.leaves.push_back({13, Vec3f(0, 1.2f, 1.0f), {0, 0, 0, 1}, 1.0f, 0});
  s.trees = 1;
  return s;
}

}  // namespace

TEST(Skeleton, SmoothingStraightensTheZigZagAndKeepsRootsAndTips) {
  skeleton::Skeleton raw;
  raw.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  for (int i = 1; i <= 10; ++i) raw.add_node(Vec3d(i % 2 ? 0.1 : -0.1, i * 0.2, 0), i - 1, false, 0, i);
  const skeleton::Skeleton smooth = skeleton::smooth(raw, 10, 0.5);
  double before = 0, after = 0;
  for (int i = 1; i < 10; ++i) {
    before += std::fabs(raw.positions[static_cast<std::size_t>(i)].x);
    after += std::fabs(smooth.positions[static_cast<std::size_t>(i)].x);
  }
  EXPECT_LT(after, before * 0.2);
  EXPECT_EQ(smooth.positions[0], raw.positions[0]);
  EXPECT_EQ(smooth.positions[10], raw.positions[10]);
  EXPECT_EQ(smooth.parent, raw.parent);
}

TEST(Skeleton, PruningDropsShortTwigsWithTheirLeaves) {
  const skeleton::Skeleton pruned = skeleton::prune(zigzag(), 0.3, 1);
  pruned.validate();
  EXPECT_EQ(pruned.size(), 13u);  // the twig (one node) went; the long branch stayed
  ASSERT_EQ(pruned.leaves.size(), 1u);
  EXPECT_EQ(pruned.positions[static_cast<std::size_t>(pruned.leaves[0].node)], Vec3d(0.0, 1.2, 1.0));
}

class SkeletonFiles : public test::ScratchTest {};

TEST_F(SkeletonFiles, PlyHoldsParentsRadiiAndEdgesAndObjHoldsPolylines) {
  skeleton::Skeleton s = zigzag();
  s.radius[3] = 0.25f;
  io::write_skeleton_file(s, dir_ / "t.ply");
  io::write_skeleton_file(s, dir_ / "t.obj");
  std::ifstream in(dir_ / "t.ply", std::ios::binary);
  std::string line, header;
  while (std::getline(in, line) && line != "end_header") header += line + "\n";
  EXPECT_NE(header.find("element vertex 14\nproperty float x\nproperty float y\nproperty float z\nproperty float radius\n"
                        "property int parent\nproperty int depth\nproperty int order\nproperty int tree\nelement edge 13\n"),
            std::string::npos)
      << header;
  struct Vertex {
    float x, y, z, radius;
    std::int32_t parent, depth, order, tree;
  };
  std::vector<Vertex> vertices(14);
  in.read(reinterpret_cast<char*>(vertices.data()), 14 * sizeof(Vertex));
  EXPECT_EQ(vertices[0].parent, -1);
  EXPECT_EQ(vertices[12].parent, 6);
  EXPECT_EQ(vertices[12].depth, 7);
  EXPECT_EQ(vertices[10].order, 0);  // the zigzag's main axis
  EXPECT_EQ(vertices[11].order, 1);  // node 5's second child
  EXPECT_EQ(vertices[12].order, 1);  // node 6's second child
  EXPECT_EQ(vertices[13].order, 1);  // node 12's first child keeps its order
  EXPECT_FLOAT_EQ(vertices[3].radius, 0.25f);
  EXPECT_FLOAT_EQ(vertices[13].z, 1.0f);
  std::int32_t edge[2];
  in.read(reinterpret_cast<char*>(edge), sizeof(edge));
  EXPECT_EQ(edge[0], 0);
  EXPECT_EQ(edge[1], 1);
  // OBJ: every edge appears once, in polylines that break at branching nodes.
  std::ifstream obj(dir_ / "t.obj");
  std::size_t segments = 0, lines = 0;
  while (std::getline(obj, line)) {
    if (line.rfind("l ", 0) != 0) continue;
    ++lines;
    segments += static_cast<std::size_t>(std::count(line.begin(), line.end(), ' ')) - 1;
  }
  EXPECT_EQ(segments, 13u);
  EXPECT_EQ(lines, 5u);  // root..5, 5..6, 6..10, 5..11, 6..13
}

TEST(PipeRadii, ParentsCarryTheENormOfTheirChildren) {
  // A fork: root 0 -> 1 -> {2, 3}; 3 -> 4.
  skeleton::Skeleton s;
  s.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  s.add_node(Vec3d(0, 1, 0), 0, false, 0, 1);
  s.add_node(Vec3d(-1, 2, 0), 1, false, 0, 2);
  s.add_node(Vec3d(1, 2, 0), 1, false, 0, 2);
  s.add_node(Vec3d(1, 3, 0), 3, false, 0, 3);
  s.trees = 1;
  skeleton::PipeSettings p;
  p.tip_radius = 0.01;
  p.exponent = 2.5;
  const skeleton::Skeleton r = skeleton::pipe_radii(s, p);
  const double fork = std::pow(2 * std::pow(0.01, 2.5), 1 / 2.5);
  EXPECT_FLOAT_EQ(r.radius[2], 0.01f);
  EXPECT_FLOAT_EQ(r.radius[4], 0.01f);
  EXPECT_FLOAT_EQ(r.radius[3], 0.01f);  // one child: the same radius
  EXPECT_FLOAT_EQ(r.radius[1], static_cast<float>(fork));
  EXPECT_FLOAT_EQ(r.radius[0], static_cast<float>(fork));
  p.root_radius = 0.5;
  const skeleton::Skeleton scaled = skeleton::pipe_radii(s, p);
  EXPECT_FLOAT_EQ(scaled.radius[0], 0.5f);
  EXPECT_FLOAT_EQ(scaled.radius[2], static_cast<float>(0.01 * 0.5 / fork));
  p.root_radius = 0;
  p.min_radius = 0.012;
  p.max_radius = 0.0125;
  const skeleton::Skeleton clamped = skeleton::pipe_radii(s, p);
  EXPECT_FLOAT_EQ(clamped.radius[2], 0.012f);
  EXPECT_FLOAT_EQ(clamped.radius[0], 0.0125f);
}

namespace {

// A tree grown into a ball of points above the root, for the radius tests.
skeleton::Skeleton grown_tree() {
  io::PointCloud points;
  RandomStream random(11, "taper ball");
  while (points.size() < 3000) {
    const Vec3d q(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1));
    if (q.length2() > 1) continue;
    points.push_back(Vec3f(Vec3d(0, 2, 0) + q * 0.8), 0.4f, 0.05f, 1.0f, 0.0f, 0);
  }
  sca::GrowthInput input;
  input.points = &points;
  input.roots = {Vec3d(0, 0, 0)};
  sca::GrowthSettings settings;
  settings.segment_length = 0.05;
  settings.trunk = true;  // the trunk rule carries it up to the ball
  return sca::grow(input, settings);
}

}  // namespace

// The taper: every run's top keeps its pipe radius, the run thickens linearly by arc length to its
// base, no node is thicker than its parent, and root_radius still holds.
TEST(PipeRadii, TaperThickensEachRunTowardItsBaseAndNeverGrowsTowardTheTips) {
  const skeleton::Skeleton tree = grown_tree();
  ASSERT_GT(tree.size(), 500u);
  skeleton::PipeSettings p;
  p.tip_radius = 0.004;
  const skeleton::Skeleton pipe = skeleton::pipe_radii(tree, p);
  p.taper = 0.6;
  const skeleton::Skeleton tapered = skeleton::pipe_radii(tree, p);
  ASSERT_EQ(tapered.size(), tree.size());
  for (std::size_t i = 0; i < tree.size(); ++i) {
    if (tree.parent[i] < 0) {
      EXPECT_FLOAT_EQ(tapered.radius[i], 1.6f * pipe.radius[i]);
    } else {
      EXPECT_LE(tapered.radius[i], tapered.radius[static_cast<std::size_t>(tree.parent[i])] * (1 + 1e-6f)) << "node " << i;
      EXPECT_GE(tapered.radius[i], pipe.radius[i] * (1 - 1e-6f)) << "node " << i;
    }
  }
  std::size_t long_runs = 0;
  for (const auto& run : tree.runs()) {
    const auto top = static_cast<std::size_t>(run.back());
    EXPECT_FLOAT_EQ(tapered.radius[top], pipe.radius[top]);
    if (run.size() < 4) continue;
    ++long_runs;
    // Linear in the arc length still to go: (r - r_top) / remaining is the same all along.
    std::vector<double> remaining(run.size(), 0.0);
    for (std::size_t k = run.size() - 1; k-- > 0;) {
      remaining[k] = remaining[k + 1] + (tree.positions[static_cast<std::size_t>(run[k + 1])] -
                                         tree.positions[static_cast<std::size_t>(run[k])]).length();
    }
    const double slope = (tapered.radius[static_cast<std::size_t>(run[1])] - tapered.radius[top]) / remaining[1];
    EXPECT_GT(slope, 0) << "a run of " << run.size() << " nodes does not taper";
    for (std::size_t k = 2; k + 1 < run.size(); ++k) {
      EXPECT_NEAR(tapered.radius[static_cast<std::size_t>(run[k])] - tapered.radius[top], slope * remaining[k], 1e-6);
    }
  }
  EXPECT_GT(long_runs, 20u);
  p.root_radius = 0.05;
  const skeleton::Skeleton scaled = skeleton::pipe_radii(tree, p);
  EXPECT_FLOAT_EQ(scaled.radius[0], 0.05f);
}

// The flare: buttress roots from the trunk down to the ground around every tree, spread evenly,
// thinning outwards, and the whole tree still never thickens from a root to a tip.
TEST(PipeRadii, FlareAddsButtressRootsThatReachTheGroundAroundTheTrunk) {
  const skeleton::Skeleton tree = grown_tree();
  skeleton::PipeSettings p;
  p.taper = 0.3;
  const skeleton::Skeleton plain = skeleton::pipe_radii(tree, p);
  p.flare = 1.5;
  p.flare_height = 3;
  p.flare_lobes = 5;
  const skeleton::Skeleton flared = skeleton::pipe_radii(tree, p);
  flared.validate();
  ASSERT_GT(flared.size(), tree.size());
  const std::size_t added = flared.size() - tree.size();
  EXPECT_EQ(added % 5, 0u);
  for (std::size_t i = 0; i < tree.size(); ++i) EXPECT_EQ(flared.radius[i], plain.radius[i]);  // the tree as it was
  const double R = flared.radius[0];
  const Vec3d root = flared.positions[0];
  std::vector<double> foot_angles;
  const auto kids = flared.children();
  for (std::size_t i = tree.size(); i < flared.size(); ++i) {
    const auto parent = static_cast<std::size_t>(flared.parent[i]);
    EXPECT_LE(flared.radius[i], flared.radius[parent]);
    EXPECT_EQ(flared.tree[i], 0);
    EXPECT_TRUE(flared.trunk[i]);
    if (!kids[i].empty()) continue;
    // A foot: on the ground, out beyond the trunk by the flare.
    EXPECT_NEAR(flared.positions[i].y, root.y, 1e-9);
    const double out = std::hypot(flared.positions[i].x - root.x, flared.positions[i].z - root.z);
    EXPECT_NEAR(out, R * 2.5, 0.02 * R + 0.01) << "foot " << i;
    foot_angles.push_back(std::atan2(flared.positions[i].z - root.z, flared.positions[i].x - root.x));
  }
  ASSERT_EQ(foot_angles.size(), 5u);
  std::sort(foot_angles.begin(), foot_angles.end());
  for (std::size_t k = 0; k < 5; ++k) {
    const double gap = k + 1 < 5 ? foot_angles[k + 1] - foot_angles[k] : foot_angles[0] + 2 * kPi - foot_angles[4];
    EXPECT_NEAR(gap, 2 * kPi / 5, 0.05);
  }
  // The lobes leave the trunk above the root, at about flare_height root radii.
  const auto first = static_cast<std::size_t>(flared.parent[tree.size()]);
  EXPECT_GT(flared.positions[first].y - root.y, 2 * R);
}

TEST(Skeleton, OrderIsKeptThroughPruningAndTheBinaryFormAndFollowsTheRuleFromOldCaches) {
  const skeleton::Skeleton s = zigzag();
  EXPECT_EQ(s.order, (std::vector<std::int32_t>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1}));
  EXPECT_EQ(s.order, skeleton::branch_orders(s.parent));
  // Pruning the twig off node 5 leaves node 6's branch its order 1.
  const skeleton::Skeleton pruned = skeleton::prune(s, 0.3, 1);
  EXPECT_EQ(pruned.order.back(), 1);
  EXPECT_EQ(pruned.order[pruned.size() - 2], 1);
  std::stringstream now;
  skeleton::write_skeleton_binary(s, now);
  EXPECT_EQ(skeleton::read_skeleton_binary(now).order, s.order);
  // The form before `order` (a cache written by an earlier scatree): the same arrays without it.
  std::stringstream old;
  old.write("SCTSKEL1", 8);
  write_array(old, s.positions);
  write_array(old, s.parent);
  write_array(old, s.depth);
  write_array(old, s.trunk);
  write_array(old, s.tree);
  write_array(old, s.born);
  write_array(old, s.radius);
  write_array(old, s.leaves);
  const std::int32_t counts[2] = {s.iterations, s.trees};
  old.write(reinterpret_cast<const char*>(counts), sizeof(counts));
  const skeleton::Skeleton back = skeleton::read_skeleton_binary(old);
  EXPECT_EQ(back.order, s.order);
  EXPECT_EQ(back.parent, s.parent);
  // A node added later still follows the rule.
  skeleton::Skeleton grown = back;
  grown.add_node(Vec3d(0.5, 1.0, 0), 5, false, 0, 9);
  EXPECT_EQ(grown.order.back(), 1);
  grown.add_node(Vec3d(0.5, 3.0, 0), 10, false, 0, 11);
  EXPECT_EQ(grown.order.back(), 0);
}

TEST_F(SkeletonFiles, PointTargetsSurviveTheBinaryFormAndPlyAndOldPointDataTargetsEveryNode) {
  io::PointCloud points;
  points.push_back(Vec3f(0, 1, 0), 0.3f, 0.05f, 1, 0, 0);
  points.push_back(Vec3f(1, 1, 0), 0.3f, 0.05f, 1, 0, 1, 2, 1, 3);
  EXPECT_TRUE(points.has_targets());
  std::stringstream now;
  io::write_points_binary(points, now);
  const io::PointCloud back = io::read_points_binary(now);
  EXPECT_EQ(back.target_tree, points.target_tree);
  EXPECT_EQ(back.target_order_min, points.target_order_min);
  EXPECT_EQ(back.target_order_max, points.target_order_max);
  io::write_point_ply(points, dir_ / "p.ply");
  const io::PointCloud file = io::read_point_file(dir_ / "p.ply", io::PointAttributes{});
  EXPECT_EQ(file.target_tree, points.target_tree);
  EXPECT_EQ(file.target_order_min, points.target_order_min);
  EXPECT_EQ(file.target_order_max, points.target_order_max);
  // Without targets, a PLY holds no target columns (files as before); a file's defaults fill in.
  io::PointCloud plain;
  plain.push_back(Vec3f(0, 1, 0), 0.3f, 0.05f, 1, 0, 0);
  io::write_point_ply(plain, dir_ / "plain.ply");
  std::ifstream in(dir_ / "plain.ply", std::ios::binary);
  std::string header((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(header.find("target_"), std::string::npos);
  io::PointAttributes defaults;
  defaults.target_tree = 1;
  defaults.target_order_min = 2;
  const io::PointCloud filled = io::read_point_file(dir_ / "plain.ply", defaults);
  EXPECT_EQ(filled.target_tree[0], 1);
  EXPECT_EQ(filled.target_order_min[0], 2);
  EXPECT_EQ(filled.target_order_max[0], io::kAnyOrder);
  // The form before targets.
  std::stringstream old;
  old.write("SCTPNTS1", 8);
  write_array(old, points.positions);
  write_array(old, points.influence_radius);
  write_array(old, points.kill_distance);
  write_array(old, points.weight);
  write_array(old, points.leaf_chance);
  write_array(old, points.cloud);
  const io::PointCloud before = io::read_points_binary(old);
  EXPECT_EQ(before.target_tree, std::vector<std::int32_t>(2, io::kAnyTree));
  EXPECT_EQ(before.target_order_max, std::vector<std::int32_t>(2, io::kAnyOrder));
  EXPECT_FALSE(before.has_targets());
  // A range the wrong way round is refused.
  points.target_order_min[1] = 5;
  EXPECT_THROW(points.validate(), RuntimeError);
}
