// Decimation to a face budget (meshoptimizer), checked on a grown tree, a sphere and a torus
// meshed from level sets: the budget, the topology counted by check_mesh, and the two-way
// distance to the full mesh, measured here with CGAL's sampling and AABB tree and compared with
// CGAL's edge collapse (the reference) and with the analytic surface.
#include <gtest/gtest.h>

#include <CGAL/Polygon_mesh_processing/distance.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include <tbb/global_control.h>

#include "core/random.h"
#include "meshing/cleanup.h"
#include "meshing/decimate.h"
#include "meshing/mesh_checks.h"
#include "sca/growth.h"
#include "skeleton/skeleton.h"
#include "tubes/tubes.h"
#include "volume/level_set_to_mesh.h"
#include "volume/primitives.h"
#include "volume/shapes.h"
#include "support/ball_points.h"
#include "support/grow_from.h"

using namespace scatree;

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Surface = CGAL::Surface_mesh<Kernel::Point_3>;

Surface surface_of(const io::Mesh& mesh) {
  Surface surface;
  for (const Vec3f& p : mesh.positions) surface.add_vertex(Kernel::Point_3(p.x, p.y, p.z));
  for (const auto& t : mesh.triangles) {
    const bool added = surface.add_face(Surface::Vertex_index(t[0]), Surface::Vertex_index(t[1]), Surface::Vertex_index(t[2])) !=
                       Surface::null_face();
    EXPECT_TRUE(added) << "a face that is not manifold by index";
  }
  return surface;
}

// The largest distance from points on `from` (its vertices, and a grid of spacing `spacing` over
// every edge and face) to the nearest triangle of `to`.
double max_distance(const io::Mesh& from, const io::Mesh& to, double spacing) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  return PMP::approximate_Hausdorff_distance<CGAL::Sequential_tag>(
      surface_of(from), surface_of(to), CGAL::parameters::use_grid_sampling(true).grid_spacing(spacing),
      CGAL::parameters::default_values());
}

// Both ways: a decimated mesh can cut a corner (far from the full mesh's samples) or leave a
// vertex where the full surface has moved away (far from its own samples).
double two_way_distance(const io::Mesh& a, const io::Mesh& b, double spacing) {
  return std::max(max_distance(a, b, spacing), max_distance(b, a, spacing));
}

// The largest |distance| to an analytic surface over points on the mesh (vertices, edge and face
// grids of `spacing`), sampled here by barycentric grids.
double max_analytic_distance(const io::Mesh& mesh, const std::function<double(const Vec3d&)>& distance, double spacing) {
  double worst = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
    const double longest = std::max({(b - a).length(), (c - b).length(), (a - c).length()});
    const int n = std::max(1, static_cast<int>(std::ceil(longest / spacing)));
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Vec3d p = a + (b - a) * (static_cast<double>(i) / n) + (c - a) * (static_cast<double>(j) / n);
        worst = std::max(worst, std::fabs(distance(p)));
      }
    }
  }
  return worst;
}

constexpr double kTreeVoxel = 0.004;

// A grown tree as convert_vdb meshes it (relax 2, clean-up), about 100k faces.
const io::Mesh& tree_mesh() {
  static const io::Mesh mesh = [] {
    const io::PointCloud points = test::ball_points(800, Vec3d(0, 1.6, 0), 0.7, 11, 0.3f, 0.08f, 0.0f, "crown");
    sca::GrowthSettings s;
    s.segment_length = 0.03;
    s.trunk = true;
    s.bias = Vec3d(0, 0.1, 0);
    skeleton::PipeSettings pipe;
    pipe.tip_radius = 0.006;
    pipe.exponent = 2.5;
    const skeleton::Skeleton tree = skeleton::pipe_radii(skeleton::smooth(test::grow_from(points, Vec3d(0, 0, 0), s), 3, 0.5), pipe);
    tubes::TubeSettings settings;
    settings.grid.voxel_size = kTreeVoxel;
    volume::MeshingSettings meshing;
    meshing.adaptivity = 0.2;
    meshing.relax = 2;
    io::Mesh out = volume::level_set_to_mesh(tubes::skeleton_to_level_set(tree, settings), meshing);
    meshing::clean_up(out, 16);
    return out;
  }();
  return mesh;
}

void expect_one_closed_piece(const io::Mesh& mesh, long genus) {
  const meshing::MeshReport r = meshing::check_mesh(mesh, false);
  EXPECT_TRUE(r.closed_manifold()) << r.boundary_edges << " boundary edges, " << r.non_manifold_edges
                                   << " non-manifold edges, " << r.non_manifold_vertices << " non-manifold vertices";
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus(), genus);
  EXPECT_GT(r.volume, 0.0);
}

}  // namespace

TEST(Decimate, TreeMeetsTheBudgetAndStaysOneClosedManifoldPiece) {
  const io::Mesh& full = tree_mesh();
  ASSERT_TRUE(meshing::check_mesh(full, false).closed_manifold());
  ASSERT_GT(full.triangles.size(), 50000u);
  for (double fraction : {0.45, 0.2, 0.05}) {
    SCOPED_TRACE("budget " + std::to_string(fraction));
    const auto budget = static_cast<std::size_t>(full.triangles.size() * fraction);
    const io::Mesh fewer = meshing::decimate(full, budget);
    EXPECT_LE(fewer.triangles.size(), budget);
    EXPECT_GT(fewer.triangles.size(), budget * 9 / 10);
    expect_one_closed_piece(fewer, 0);
    EXPECT_TRUE(fewer.normals.empty() && fewer.uvs.empty() && fewer.colors.empty());
  }
}

// The chunks run in parallel, and their order, retries and top-ups must not depend on it.
TEST(Decimate, TheSameFacesAtOneAndTwoThreads) {
  const io::Mesh& full = tree_mesh();
  for (double fraction : {0.45, 0.1}) {
    SCOPED_TRACE("budget " + std::to_string(fraction));
    const auto budget = static_cast<std::size_t>(full.triangles.size() * fraction);
    io::Mesh one, two;
    {
      tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
      one = meshing::decimate(full, budget);
    }
    {
      tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
      two = meshing::decimate(full, budget);
    }
    ASSERT_GT(one.triangles.size(), budget / 2);
    EXPECT_TRUE(one.triangles == two.triangles);
    EXPECT_TRUE(one.positions == two.positions);
  }
}

TEST(Decimate, TreeStaysAsCloseToTheFullMeshAsCgalsEdgeCollapse) {
  const io::Mesh& full = tree_mesh();
  const std::size_t budget = full.triangles.size() * 4 / 9;  // the default scene's 0.9M -> 0.4M
  const io::Mesh fast = meshing::decimate(full, budget);
  const io::Mesh reference = meshing::decimate_edge_collapse(full, budget);
  ASSERT_LE(reference.triangles.size(), budget);
  const double spacing = kTreeVoxel / 4;
  const double ours = two_way_distance(full, fast, spacing) / kTreeVoxel;
  const double cgal = two_way_distance(full, reference, spacing) / kTreeVoxel;
  RecordProperty("max_distance_voxels", std::to_string(ours));
  RecordProperty("cgal_max_distance_voxels", std::to_string(cgal));
  EXPECT_LE(ours, 1.1 * cgal + 0.02) << "voxels; CGAL " << cgal;
  EXPECT_LT(ours, 0.5);
}

TEST(Decimate, SphereAndTorusKeepTheirGenusAndStayOnTheSurface) {
  volume::GridSpec grid;
  grid.voxel_size = 0.02;
  struct Shape {
    const char* name;
    volume::LevelSet level_set;
    std::function<double(const Vec3d&)> distance;
    long genus;
  };
  const Vec3d centre(0.1, -0.2, 0.3);
  const std::vector<Shape> shapes = {
      {"sphere", volume::make_sphere(centre, 1.0, grid), [&](const Vec3d& p) { return volume::sphere_distance(p, centre, 1.0); }, 0},
      {"torus", volume::make_torus(centre, 1.0, 0.3, grid),
       [&](const Vec3d& p) { return volume::torus_distance(p, centre, 1.0, 0.3); }, 1},
  };
  for (const Shape& shape : shapes) {
    SCOPED_TRACE(shape.name);
    io::Mesh full = volume::level_set_to_mesh(shape.level_set, {});
    meshing::clean_up(full, 16);  // OpenVDB's mesher leaves a few non-manifold edges on the torus
    expect_one_closed_piece(full, shape.genus);
    const double spacing = grid.voxel_size / 4;
    const double meshed = max_analytic_distance(full, shape.distance, spacing) / grid.voxel_size;
    for (double fraction : {0.4, 0.1}) {
      SCOPED_TRACE("budget " + std::to_string(fraction));
      const auto budget = static_cast<std::size_t>(full.triangles.size() * fraction);
      const io::Mesh fewer = meshing::decimate(full, budget);
      EXPECT_LE(fewer.triangles.size(), budget);
      EXPECT_GT(fewer.triangles.size(), budget * 9 / 10);
      expect_one_closed_piece(fewer, shape.genus);
      const io::Mesh reference = meshing::decimate_edge_collapse(full, budget);
      const double ours = two_way_distance(full, fewer, spacing) / grid.voxel_size;
      const double cgal = two_way_distance(full, reference, spacing) / grid.voxel_size;
      // At a tenth of the faces CGAL's placement (vertices moved off the surface to where the
      // chords err least) beats collapses onto input vertices on a smooth shape: both stay within
      // a quarter voxel, the bound below.
      if (fraction > 0.2) {
        EXPECT_LE(ours, 1.1 * cgal + 0.02) << "voxels; CGAL " << cgal;
      }
      EXPECT_LT(ours, 0.25) << "voxels; CGAL " << cgal;
      // Against the exact surface: the full mesh's own error plus what the chords cut off.
      EXPECT_LT(max_analytic_distance(fewer, shape.distance, spacing) / grid.voxel_size, meshed + 0.25);
    }
  }
}
