// Skeleton smoothing, pruning and files.
#include <gtest/gtest.h>

#include <fstream>

#include "io/skeleton_files.h"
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
                        "property int parent\nproperty int depth\nproperty int tree\nelement edge 13\n"),
            std::string::npos)
      << header;
  struct Vertex {
    float x, y, z, radius;
    std::int32_t parent, depth, tree;
  };
  std::vector<Vertex> vertices(14);
  in.read(reinterpret_cast<char*>(vertices.data()), 14 * sizeof(Vertex));
  EXPECT_EQ(vertices[0].parent, -1);
  EXPECT_EQ(vertices[12].parent, 6);
  EXPECT_EQ(vertices[12].depth, 7);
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
