// Meshing tile by tile (convert_vdb) against meshing the whole grid at once: on a grown, forked
// tree, the tiles give the same closed, one-piece mesh as level_set_to_mesh and clean_up, up to
// vertex order, at any tile size and thread count; decimated per tile, it stays closed and in one
// piece.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>

#include "meshing/cleanup.h"
#include "meshing/mesh_checks.h"
#include "meshing/tiled_mesh.h"
#include "sca/growth.h"
#include "skeleton/skeleton.h"
#include "support/ball_points.h"
#include "support/grow_from.h"
#include "tubes/tubes.h"
#include "volume/level_set_to_mesh.h"
#include "volume/operations.h"
#include "volume/primitives.h"

using namespace scatree;

namespace {

constexpr double kVoxel = 0.004;

// A tree of some hundred branches, forks at every scale, twigs three voxels thick.
const volume::LevelSet& tree_level_set() {
  static const volume::LevelSet level_set = [] {
    const io::PointCloud points = test::ball_points(600, Vec3d(0, 1.2, 0), 0.5, 7, 0.3f, 0.08f, 0.0f, "crown");
    sca::GrowthSettings s;
    s.segment_length = 0.03;
    s.trunk = true;
    skeleton::PipeSettings pipe;
    pipe.tip_radius = 0.006;
    pipe.exponent = 2.5;
    const skeleton::Skeleton tree = skeleton::pipe_radii(test::grow_from(points, Vec3d(0, 0, 0), s), pipe);
    tubes::TubeSettings settings;
    settings.grid.voxel_size = kVoxel;
    return tubes::skeleton_to_level_set(tree, settings);
  }();
  return level_set;
}

io::Mesh whole(const volume::MeshingSettings& settings) {
  io::Mesh mesh = volume::level_set_to_mesh(tree_level_set(), settings);
  meshing::CleanupReport report;  // clean_up's two steps, with the tiles' default speck volume
  meshing::drop_small_pieces(mesh, 16, report, kVoxel * kVoxel * kVoxel);
  meshing::separate_coincident_vertices(mesh, report);
  return mesh;
}

// Decimated per tile unless `whole_decimation` (the path a hero tree takes; the test tree is
// small enough to be decimated whole by default).
io::Mesh tiled(const volume::MeshingSettings& settings, int tile_voxels, std::size_t max_faces = 0,
               meshing::TiledMeshReport* report = nullptr, bool whole_decimation = false) {
  meshing::TiledMeshing s;
  s.meshing = settings;
  s.tile_voxels = tile_voxels;
  s.max_faces = max_faces;
  if (!whole_decimation) s.whole_decimation_faces = 0;
  return meshing::mesh_level_set(tree_level_set(), s, report);
}

// For each vertex of `a`, the vertex of `b` within `tolerance` of it (there must be exactly one),
// found through a hash of cells `tolerance` wide.
std::vector<std::uint32_t> match_vertices(const io::Mesh& a, const io::Mesh& b, double tolerance) {
  auto cell = [&](const Vec3f& p) {
    return std::array<long, 3>{static_cast<long>(std::floor(p.x / tolerance)), static_cast<long>(std::floor(p.y / tolerance)),
                               static_cast<long>(std::floor(p.z / tolerance))};
  };
  std::map<std::array<long, 3>, std::vector<std::uint32_t>> grid;
  for (std::uint32_t v = 0; v < b.positions.size(); ++v) grid[cell(b.positions[v])].push_back(v);
  std::vector<std::uint32_t> match(a.positions.size(), UINT32_MAX);
  for (std::uint32_t v = 0; v < a.positions.size(); ++v) {
    const auto c = cell(a.positions[v]);
    int found = 0;
    for (long dz = -1; dz <= 1; ++dz) {
      for (long dy = -1; dy <= 1; ++dy) {
        for (long dx = -1; dx <= 1; ++dx) {
          const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (std::uint32_t w : it->second) {
            if ((a.positions[v] - b.positions[w]).length() <= tolerance) match[v] = w, ++found;
          }
        }
      }
    }
    if (found != 1) match[v] = UINT32_MAX;
  }
  return match;
}

// A face as a cyclic sequence of vertex indices, rotated to start at its smallest.
std::array<std::uint32_t, 3> canonical(std::array<std::uint32_t, 3> f) {
  while (f[0] != std::min({f[0], f[1], f[2]})) f = {f[1], f[2], f[0]};
  return f;
}

void expect_one_closed_piece(const io::Mesh& mesh, long genus) {
  const meshing::MeshReport r = meshing::check_mesh(mesh, false);
  EXPECT_TRUE(r.closed_manifold()) << r.boundary_edges << " boundary edges, " << r.non_manifold_edges
                                   << " non-manifold edges, " << r.non_manifold_vertices << " non-manifold vertices";
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.genus(), genus);
}

// Same faces over the same vertices, up to order: every vertex of one within 1e-5 voxel of exactly
// one vertex of the other, and the faces, so renamed, the same set with the same winding.
void expect_same_mesh(const io::Mesh& tiles, const io::Mesh& reference) {
  ASSERT_EQ(tiles.positions.size(), reference.positions.size());
  ASSERT_EQ(tiles.triangles.size(), reference.triangles.size());
  const std::vector<std::uint32_t> match = match_vertices(tiles, reference, 1e-5 * kVoxel);
  const std::size_t unmatched = static_cast<std::size_t>(std::count(match.begin(), match.end(), UINT32_MAX));
  ASSERT_EQ(unmatched, 0u) << "vertices with no single counterpart within 1e-5 voxel";
  std::vector<std::array<std::uint32_t, 3>> a, b;
  for (const auto& t : tiles.triangles) a.push_back(canonical({match[t[0]], match[t[1]], match[t[2]]}));
  for (const auto& t : reference.triangles) b.push_back(canonical({t[0], t[1], t[2]}));
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_TRUE(a == b);
}

}  // namespace

TEST(TiledMesh, GivesTheWholeGridsMeshUpToVertexOrder) {
  volume::MeshingSettings settings;
  settings.relax = 2;
  const io::Mesh reference = whole(settings);
  const meshing::MeshReport r = meshing::check_mesh(reference, false);
  ASSERT_TRUE(r.closed_manifold());
  ASSERT_EQ(r.components, 1u);
  for (int tile : {40, 4096}) {
    SCOPED_TRACE("tile " + std::to_string(tile));
    meshing::TiledMeshReport report;
    const io::Mesh mesh = tiled(settings, tile, 0, &report);
    if (tile < 4096) {
      EXPECT_GT(report.tiles, 8u);
    }
    expect_same_mesh(mesh, reference);
    expect_one_closed_piece(mesh, r.genus());
  }
}

TEST(TiledMesh, TheSameBytesAtOneAndTwoThreads) {
  volume::MeshingSettings settings;
  settings.relax = 2;
  settings.adaptivity = 0.2;
  for (const bool whole_decimation : {false, true}) {
    SCOPED_TRACE(whole_decimation ? "decimated whole" : "decimated per tile");
    io::Mesh one, two;
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
      one = tiled(settings, 64, 20000, nullptr, whole_decimation);
    }
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      two = tiled(settings, 64, 20000, nullptr, whole_decimation);
    }
    ASSERT_EQ(one.positions.size(), two.positions.size());
    ASSERT_EQ(one.triangles.size(), two.triangles.size());
    EXPECT_TRUE(std::equal(one.positions.begin(), one.positions.end(), two.positions.begin()));
    EXPECT_TRUE(std::equal(one.normals.begin(), one.normals.end(), two.normals.begin()));
    EXPECT_TRUE(one.triangles == two.triangles);
  }
}

TEST(TiledMesh, TileSizeLeavesTheTopologyAloneWithAdaptivityAndDecimation) {
  volume::MeshingSettings settings;
  settings.relax = 2;
  const long genus = meshing::check_mesh(whole(settings), false).genus();
  settings.adaptivity = 0.2;
  const io::Mesh reference = whole(settings);
  for (int tile : {48, 128}) {
    SCOPED_TRACE("tile " + std::to_string(tile));
    const io::Mesh adaptive = tiled(settings, tile);
    expect_one_closed_piece(adaptive, genus);
    // Adaptivity merges within leaves, which tiles never cut: the face count moves by a few at most.
    EXPECT_NEAR(static_cast<double>(adaptive.triangles.size()), static_cast<double>(reference.triangles.size()),
                0.01 * reference.triangles.size());
    const std::size_t budget = reference.triangles.size() / 4;
    meshing::TiledMeshReport report;
    const io::Mesh fewer = tiled(settings, tile, budget, &report);
    expect_one_closed_piece(fewer, genus);
    EXPECT_EQ(report.tiles_left_whole, 0u);
    // Seams are kept as they are, so small tiles reach their share less well.
    EXPECT_LE(fewer.triangles.size(), tile >= 128 ? budget * 11 / 10 : budget * 3 / 2);
    EXPECT_GT(fewer.triangles.size(), budget / 2);
    // Stitched whole and then decimated, as a surface under whole_decimation_faces is: closed, in
    // one piece, within the budget, with a unit normal a vertex.
    const io::Mesh at_once = tiled(settings, tile, budget, nullptr, true);
    expect_one_closed_piece(at_once, genus);
    EXPECT_LE(at_once.triangles.size(), budget);
    EXPECT_GT(at_once.triangles.size(), budget * 9 / 10);
    ASSERT_EQ(at_once.normals.size(), at_once.positions.size());
    for (const Vec3f& n : at_once.normals) ASSERT_NEAR(n.length(), 1.0f, 1e-4f);
  }
}

// A ball with two cavities: one of 0.4 voxel's radius round a voxel centre, the kind of air
// pocket a level set leaves where branches nearly touch, and one of 3 voxels. The first is
// dropped by its volume, the second kept, whatever the tile size.
TEST(TiledMesh, CavitiesUnderAVoxelAreDroppedAndLargerOnesKept) {
  volume::GridSpec grid;
  grid.voxel_size = 0.05;
  const double vs = grid.voxel_size;
  const volume::LevelSet ball = volume::combine(
      {volume::make_sphere(Vec3d(0, 0, 0), 0.6, grid), volume::make_sphere(Vec3d(2 * vs, vs, 0), 0.4 * vs, grid),
       volume::make_sphere(Vec3d(-0.3, 0, 0.05), 3 * vs, grid)},
      volume::CsgOperation::kSubtract);
  auto pieces = [&](double min_volume, int tile) {
    meshing::TiledMeshing s;
    s.tile_voxels = tile;
    s.min_piece_faces = 0;  // the volume alone decides
    s.min_piece_volume = min_volume;
    const io::Mesh mesh = meshing::mesh_level_set(ball, s);
    EXPECT_TRUE(meshing::check_mesh(mesh, false).closed_manifold());
    // Signed volume per piece, independently of the cleanup's own sum.
    const std::vector<std::uint32_t> piece = meshing::pieces_of(mesh);
    std::map<std::uint32_t, double> volume;
    for (const auto& t : mesh.triangles) {
      const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
      volume[piece[t[0]]] += (a ^ (b % c)) / 6;
    }
    std::vector<double> volumes;
    for (const auto& [name, v] : volume) volumes.push_back(v);
    std::sort(volumes.begin(), volumes.end());
    return volumes;
  };
  const std::vector<double> all = pieces(0, 4096);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_LT(all[0], -0.8 * (4.0 / 3) * M_PI * std::pow(3 * vs, 3));  // the larger cavity, inside out
  EXPECT_LT(all[1], 0);
  EXPECT_GT(all[1], -vs * vs * vs);  // the speck: less than a voxel
  EXPECT_GT(all[2], 0);
  for (int tile : {16, 4096}) {
    SCOPED_TRACE("tile " + std::to_string(tile));
    const std::vector<double> kept = pieces(1.0, tile);
    ASSERT_EQ(kept.size(), 2u);
    EXPECT_NEAR(kept[0], all[0], 1e-9);
    EXPECT_NEAR(kept[1], all[2], 1e-9);
  }
}

// Two meshings of one level set, the second decimated (convert_vdb's mesh and render_mesh): the
// second starts from the surface the first kept, and both come out bit for bit as they do alone.
// The undecimated mesh, given its normals once at the end, also matches the per-tile path's.
TEST(TiledMesh, ASurfaceKeptForReuseGivesTheSameMeshesAsMeshingAgain) {
  volume::MeshingSettings settings;
  settings.relax = 2;
  settings.adaptivity = 0.2;
  meshing::TiledMeshing s;
  s.meshing = settings;
  s.tile_voxels = 64;
  auto same = [](const io::Mesh& a, const io::Mesh& b) {
    EXPECT_TRUE(a.positions == b.positions);
    EXPECT_TRUE(a.normals == b.normals);
    EXPECT_TRUE(a.triangles == b.triangles);
    EXPECT_FALSE(a.normals.empty());
  };
  std::shared_ptr<const meshing::MeshedSurface> kept;
  meshing::TiledMeshReport first_report;
  const io::Mesh full = meshing::mesh_level_set(tree_level_set(), s, &first_report, nullptr, &kept);
  ASSERT_TRUE(kept);
  EXPECT_TRUE(kept->mesh.normals.empty());
  EXPECT_EQ(kept->mesh.triangles.size(), full.triangles.size());
  same(full, meshing::mesh_level_set(tree_level_set(), s));
  same(full, tiled(settings, 64));  // normals per tile, whole_decimation_faces 0

  meshing::TiledMeshing decimated = s;
  decimated.max_faces = 20000;
  meshing::TiledMeshReport reused_report;
  const io::Mesh from_kept = meshing::mesh_level_set(tree_level_set(), decimated, &reused_report, kept.get());
  EXPECT_LE(from_kept.triangles.size(), 20000u);
  same(from_kept, meshing::mesh_level_set(tree_level_set(), decimated));
  EXPECT_EQ(reused_report.faces_before_decimation, first_report.faces_before_decimation);
  EXPECT_EQ(reused_report.tiles, first_report.tiles);
}
