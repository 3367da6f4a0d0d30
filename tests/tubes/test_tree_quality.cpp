// The meshing promise on a grown tree of a few thousand nodes: one closed, 2-manifold, outward,
// genus-0 piece without self-intersections, every node inside; near the exact surface without
// the fillet, smooth at the forks with it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/random.h"
#include "meshing/cleanup.h"
#include "meshing/mesh_checks.h"
#include "sca/growth.h"
#include "support/mesh_metrics.h"
#include "skeleton/skeleton.h"
#include "tubes/tubes.h"
#include "volume/level_set_to_mesh.h"
#include "volume/shapes.h"
#include "support/ball_points.h"
#include "support/grow_from.h"

using namespace scatree;

namespace {

constexpr double kVoxel = 0.0025;

skeleton::Skeleton grown_tree() {
  const io::PointCloud points = test::ball_points(1500, Vec3d(0, 1.6, 0), 0.7, 11, 0.3f, 0.08f, 0.0f, "crown");
  sca::GrowthSettings s;
  s.segment_length = 0.03;
  s.trunk = true;
  s.bias = Vec3d(0, 0.1, 0);
  skeleton::Skeleton tree = skeleton::smooth(test::grow_from(points, Vec3d(0, 0, 0), s), 3, 0.5);
  skeleton::PipeSettings pipe;
  pipe.tip_radius = 0.004;
  pipe.exponent = 2.5;
  return skeleton::pipe_radii(tree, pipe);
}

// |distance| from p to the exact union of round cones, over every segment.
double union_distance(const skeleton::Skeleton& tree, const Vec3d& p) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const std::int32_t parent = tree.parent[i];
    if (parent < 0) continue;
    const auto q = static_cast<std::size_t>(parent);
    d = std::min(d, tubes::round_cone_distance(p, tree.positions[q], tree.positions[i], tree.radius[q], tree.radius[i]));
  }
  return std::fabs(d);
}

}  // namespace

TEST(TreeQuality, TheMeshIsOneClosedOutwardGenusZeroPieceWithoutSelfIntersections) {
  const skeleton::Skeleton tree = grown_tree();
  ASSERT_GT(tree.size(), 1000u);
  // The radii stay above the min_twig_voxels floor, so the exact surface is the one voxelized.
  for (float r : tree.radius) ASSERT_GE(r, 0.75 * kVoxel);
  for (double fillet : {0.0, 0.004}) {
    SCOPED_TRACE("fillet " + std::to_string(fillet));
    tubes::TubeSettings settings;
    settings.grid.voxel_size = kVoxel;
    settings.fillet = fillet;
    volume::MeshingSettings meshing;
    meshing.relax = 2;
    io::Mesh mesh = volume::level_set_to_mesh(tubes::skeleton_to_level_set(tree, settings), meshing);
    meshing::clean_up(mesh, 16);
    const meshing::MeshReport report = meshing::check_mesh(mesh, true);
    EXPECT_TRUE(report.closed_manifold()) << report.boundary_edges << " boundary, " << report.non_manifold_edges
                                          << " non-manifold edges, " << report.non_manifold_vertices << " non-manifold vertices";
    EXPECT_EQ(report.components, 1u);
    EXPECT_EQ(report.genus(), 0);
    EXPECT_GT(report.volume, 0.0);
    EXPECT_FALSE(report.self_intersects);
    // Every vertex stays within the tree's box, widened by the thickest radius and two voxels.
    Vec3d lo(1e30), hi(-1e30);
    for (const Vec3d& p : tree.positions) lo = Vec3d(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)), hi = Vec3d(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
    const double margin = *std::max_element(tree.radius.begin(), tree.radius.end()) + fillet + 2 * kVoxel;
    std::size_t outside = 0;
    for (const Vec3f& p : mesh.positions) {
      outside += !(p.x > lo.x - margin && p.y > lo.y - margin && p.z > lo.z - margin && p.x < hi.x + margin && p.y < hi.y + margin && p.z < hi.z + margin);
    }
    EXPECT_EQ(outside, 0u);
    for (std::size_t i = 0; i < tree.size(); i += 7) {
      ASSERT_GT(test::winding_number(mesh, tree.positions[i]), 0.5) << "node " << i;
    }
    if (fillet == 0.0) {
      std::vector<double> error;
      for (std::size_t v = 0; v < mesh.positions.size(); v += 13) error.push_back(union_distance(tree, Vec3d(mesh.positions[v])) / kVoxel);
      std::sort(error.begin(), error.end());
      EXPECT_LT(error[error.size() * 99 / 100], 0.25);
    } else {
      EXPECT_LT(test::sharp_edge_fraction(mesh, 40.0), 0.005);

    }
  }
}
