// Skeleton -> level set -> mesh, checked against independent answers: analytic volumes, the
// distance to a union of spheres swept along each segment (computed here, not by the voxelizer's
// formula), and mesh topology counted edge by edge.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"
#include "core/random.h"
#include "meshing/decimate.h"
#include "meshing/mesh_checks.h"
#include "skeleton/skeleton.h"
#include "tubes/tubes.h"
#include "volume/level_set_grid.h"
#include "volume/level_set_to_mesh.h"
#include "volume/shapes.h"

using namespace scatree;

namespace {

// Outside a round cone, its distance is the smallest over t of |p - c(t)| - r(t): the round cone
// is the union of the spheres swept along the segment, and |p - c(t)| - r(t) is convex in t.
double swept_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, double ra, double rb) {
  auto f = [&](double t) { return (p - (a + (b - a) * t)).length() - (ra + (rb - ra) * t); };
  double lo = 0, hi = 1;
  for (int k = 0; k < 100; ++k) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    (f(m1) < f(m2) ? hi : lo) = f(m1) < f(m2) ? m2 : m1;
  }
  return std::min({f(0), f(1), f((lo + hi) / 2)});
}

double tree_distance(const skeleton::Skeleton& s, const Vec3d& p) {
  double d = 1e300;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::int32_t up = s.parent[i];
    if (up < 0) continue;
    d = std::min(d, swept_distance(p, s.positions[static_cast<std::size_t>(up)], s.positions[i],
                                   s.radius[static_cast<std::size_t>(up)], s.radius[i]));
  }
  return d;
}

// A small tree: a trunk that forks twice, radii by the pipe model.
skeleton::Skeleton small_tree() {
  skeleton::Skeleton s;
  s.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  for (int i = 1; i <= 5; ++i) s.add_node(Vec3d(0.01 * i, 0.1 * i, 0), i - 1, false, 0, i);
  for (int side : {-1, 1}) {
    std::int32_t at = 5;
    for (int i = 1; i <= 4; ++i) at = s.add_node(Vec3d(0.05 + side * 0.06 * i, 0.5 + 0.07 * i, 0.02 * i), at, false, 0, 5 + i);
    std::int32_t twig = 7;
    for (int i = 1; i <= 3; ++i) twig = s.add_node(Vec3d(side * 0.05, 0.7 + 0.05 * i, side * 0.06 * i), twig, false, 0, 8 + i);
  }
  s.trees = 1;
  skeleton::PipeSettings pipe;
  pipe.tip_radius = 0.01;
  pipe.exponent = 2.5;
  return skeleton::pipe_radii(s, pipe);
}

struct Topology {
  std::size_t non_manifold_edges = 0;  // edges not in exactly two faces
  std::size_t components = 0;
};

Topology topology(const io::Mesh& mesh) {
  // Vertices welded by position (volumeToMesh shares them already; this does not rely on it).
  std::map<std::array<float, 3>, std::uint32_t> weld;
  std::vector<std::uint32_t> id(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const auto& p = mesh.positions[i];
    id[i] = weld.emplace(std::array<float, 3>{p.x, p.y, p.z}, static_cast<std::uint32_t>(weld.size())).first->second;
  }
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  std::vector<std::uint32_t> parent(weld.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<std::uint32_t(std::uint32_t)> root = [&](std::uint32_t v) { return parent[v] == v ? v : parent[v] = root(parent[v]); };
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = id[t[k]], b = id[t[(k + 1) % 3]];
      edges[{std::min(a, b), std::max(a, b)}]++;
      parent[root(a)] = root(b);
    }
  }
  Topology out;
  for (const auto& [edge, count] : edges) out.non_manifold_edges += count != 2;
  for (std::uint32_t v = 0; v < parent.size(); ++v) out.components += root(v) == v;
  return out;
}

}  // namespace

TEST(Tubes, RoundConeDistanceIsExactOutsideAndSignedRightInside) {
  RandomStream r(3, "cones");
  for (int k = 0; k < 2000; ++k) {
    const Vec3d a(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1)), b(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
    const double ra = r.uniform(0.05, 0.4), rb = r.uniform(0.05, 0.4);
    const Vec3d p(r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5));
    const double exact = tubes::round_cone_distance(p, a, b, ra, rb), swept = swept_distance(p, a, b, ra, rb);
    if (swept > 0) {
      ASSERT_NEAR(exact, swept, 1e-6) << k;
    } else {
      ASSERT_LT(exact, 1e-9) << k;
    }
  }
}

TEST(Tubes, CapsuleVolumeIsAnalytic) {
  skeleton::Skeleton s;
  s.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  s.add_node(Vec3d(0.3, 0.8, -0.2), 0, false, 0, 1);
  s.radius = {0.1f, 0.1f};
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.01;
  const double length = Vec3d(0.3, 0.8, -0.2).length();
  const double want = M_PI * 0.01 * length + 4.0 / 3.0 * M_PI * 0.001;
  EXPECT_NEAR(tubes::skeleton_to_level_set(s, settings).volume() / want, 1.0, 0.01);
}

TEST(Tubes, TheTreeMeshIsClosedOneOutwardPieceNearTheExactSurface) {
  const skeleton::Skeleton tree = small_tree();
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.004;
  tubes::TubeReport report;
  const volume::LevelSet level_set = tubes::skeleton_to_level_set(tree, settings, &report);
  EXPECT_EQ(report.segments, tree.size());
  const io::Mesh mesh = volume::level_set_to_mesh(level_set, {});
  const Topology topo = topology(mesh);
  EXPECT_EQ(topo.non_manifold_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_GT(test::signed_volume(mesh), 0.0);
  // meshing::check_mesh says the same, adds vertex fans, genus and CGAL's self-intersection test.
  const meshing::MeshReport checked = meshing::check_mesh(mesh, true);
  EXPECT_TRUE(checked.closed_manifold());
  EXPECT_EQ(checked.components, 1u);
  EXPECT_EQ(checked.genus(), 0);
  EXPECT_FALSE(checked.self_intersects);
  EXPECT_NEAR(checked.volume, test::signed_volume(mesh), 1e-9);
  // Vertices lie on the exact union of round cones to within a quarter voxel (p99).
  std::vector<double> error;
  for (std::size_t i = 0; i < mesh.positions.size(); i += 3) error.push_back(std::fabs(tree_distance(tree, Vec3d(mesh.positions[i]))));
  std::sort(error.begin(), error.end());
  EXPECT_LT(error[error.size() * 99 / 100], 0.25 * settings.grid.voxel_size);
  // Every node is inside the mesh (winding number computed on the mesh itself).
  for (std::size_t i = 0; i < tree.size(); ++i) EXPECT_GT(test::winding_number(mesh, tree.positions[i]), 0.5) << i;
  // Normals from the field's gradient agree with the faces' own outward normals.
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  std::vector<Vec3d> face_normals(mesh.positions.size(), Vec3d(0.0));
  for (const auto& t : mesh.triangles) {
    const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
    const Vec3d n = (b - a) % (c - a);
    for (int k = 0; k < 3; ++k) face_normals[t[k]] += n;
  }
  std::size_t agree = 0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) agree += (Vec3d(mesh.normals[i]) ^ face_normals[i].normalized()) > 0.8;
  EXPECT_GT(agree, mesh.positions.size() * 99 / 100);
}

TEST(Tubes, EveryBandVoxelHoldsTheFieldOfAllConesAndForksAndNoOtherIs) {
  // The voxelizer visits only the columns and rows its scanlines allow; here every voxel of the
  // box is checked against the field taken over every cone and every pair meeting at a fork:
  // active exactly where |field| < background, with the field's value rounded to float.
  const skeleton::Skeleton tree = small_tree();
  std::vector<int> children(tree.size(), 0);
  for (std::int32_t p : tree.parent) {
    if (p >= 0) children[static_cast<std::size_t>(p)]++;
  }
  for (const auto& [half_width, fillet] : std::vector<std::pair<int, double>>{{3, 0.0}, {1, 0.0}, {2, 0.012}, {3, 0.02}}) {
    SCOPED_TRACE("half width " + std::to_string(half_width) + ", fillet " + std::to_string(fillet));
    tubes::TubeSettings settings;
    settings.grid.voxel_size = 0.008;
    settings.grid.half_width = half_width;
    settings.fillet = fillet;
    const double vs = settings.grid.voxel_size, background = static_cast<float>(half_width * vs);
    const auto grid = volume::grid_of(tubes::skeleton_to_level_set(tree, settings));
    auto distance = [&](std::size_t i, const Vec3d& p) {
      const std::size_t q = tree.parent[i] < 0 ? i : static_cast<std::size_t>(tree.parent[i]);
      return tubes::round_cone_distance(p, tree.positions[q], tree.positions[i], tree.radius[q], tree.radius[i]);
    };
    auto blend = [&](std::size_t i, std::size_t j) {
      const std::int32_t pi = tree.parent[i], pj = tree.parent[j];
      if (pj == static_cast<std::int32_t>(i)) return children[i] > 1;
      if (pi == static_cast<std::int32_t>(j)) return children[j] > 1;
      return pi >= 0 && pi == pj;
    };
    Vec3d lo(1e30), hi(-1e30);
    for (std::size_t i = 0; i < tree.size(); ++i) {
      const Vec3d& p = tree.positions[i];
      lo = Vec3d(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z));
      hi = Vec3d(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
    }
    const double margin = *std::max_element(tree.radius.begin(), tree.radius.end()) + background + fillet + vs;
    auto acc = grid->getConstAccessor();
    std::size_t band = 0, wrong = 0;
    std::vector<double> d(tree.size());
    for (int x = static_cast<int>(std::floor((lo.x - margin) / vs)); x <= static_cast<int>(std::ceil((hi.x + margin) / vs)); ++x)
      for (int y = static_cast<int>(std::floor((lo.y - margin) / vs)); y <= static_cast<int>(std::ceil((hi.y + margin) / vs)); ++y)
        for (int z = static_cast<int>(std::floor((lo.z - margin) / vs)); z <= static_cast<int>(std::ceil((hi.z + margin) / vs)); ++z) {
          const Vec3d p(x * vs, y * vs, z * vs);
          double field = std::numeric_limits<double>::infinity();
          for (std::size_t i = 0; i < tree.size(); ++i) field = std::min(field, d[i] = distance(i, p));
          if (fillet > 0) {
            for (std::size_t i = 0; i < tree.size(); ++i)
              for (std::size_t j = i + 1; j < tree.size(); ++j) {
                if (!blend(i, j)) continue;
                const double h = std::max(fillet - std::fabs(d[i] - d[j]), 0.0) / fillet;
                field = std::min(field, std::min(d[i], d[j]) - h * h * fillet * 0.25);
              }
          }
          const openvdb::Coord ijk(x, y, z);
          const bool in_band = std::fabs(field) < background;
          band += in_band;
          wrong += acc.isValueOn(ijk) != in_band || (in_band && acc.getValue(ijk) != static_cast<float>(field));
        }
    EXPECT_GT(band, 2000u);
    EXPECT_EQ(wrong, 0u) << "of " << band << " band voxels";
    EXPECT_EQ(grid->activeVoxelCount(), band);
  }
}

TEST(Tubes, ThinTwigsAreClampedNotLost) {
  skeleton::Skeleton s = small_tree();
  for (float& r : s.radius) r = 0.0005f;  // a tenth of a voxel
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.005;
  tubes::TubeReport report;
  const io::Mesh mesh = volume::level_set_to_mesh(tubes::skeleton_to_level_set(s, settings, &report), {});
  EXPECT_EQ(report.clamped_nodes, s.size());
  EXPECT_EQ(topology(mesh).components, 1u);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_GT(test::winding_number(mesh, s.positions[i]), 0.5) << i;
}

TEST(Tubes, BadSkeletonsAndBudgetsAreRefused) {
  skeleton::Skeleton s = small_tree();
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.004;
  s.radius[3] = 0.0f;
  try {
    tubes::skeleton_to_level_set(s, settings);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("skeleton node 3 has radius 0"), std::string::npos) << e.what();
  }
  s = small_tree();
  s.positions[4].y = std::nan("");
  EXPECT_THROW(tubes::skeleton_to_level_set(s, settings), RuntimeError);
  s = small_tree();
  settings.grid.voxel_size = 1e-6;
  try {
    tubes::skeleton_to_level_set(s, settings);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("over the budget"), std::string::npos) << e.what();
  }
}

// Far from the origin, as far as the voxelizer reaches, a capsule keeps its volume; past that it is
// refused (it came out empty, silently, when its bricks' keys overflowed).
TEST(Tubes, FarFromTheOriginACapsuleKeepsItsVolumeOrIsRefused) {
  auto capsule_at = [](double x) {
    skeleton::Skeleton s;
    s.add_node(Vec3d(x, 0, 0), -1, false, 0, 0);
    s.add_node(Vec3d(x + 0.3, 0.8, -0.2), 0, false, 0, 1);
    s.radius = {0.1f, 0.1f};
    return s;
  };
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.01;
  const double length = Vec3d(0.3, 0.8, -0.2).length();
  const double want = M_PI * 0.01 * length + 4.0 / 3.0 * M_PI * 0.001;
  // 2^25 voxels of 0.01 is 335,544 units; 300,000 is within reach (and exact in float).
  EXPECT_NEAR(tubes::skeleton_to_level_set(capsule_at(300000), settings).volume() / want, 1.0, 0.01);
  EXPECT_NEAR(tubes::skeleton_to_level_set(capsule_at(-300000), settings).volume() / want, 1.0, 0.01);
  try {
    tubes::skeleton_to_level_set(capsule_at(400000), settings);
    FAIL() << "a capsule past the voxelizer's reach should be refused";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("the skeleton's level set reaches"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("voxels from the origin"), std::string::npos) << e.what();
  }
}

TEST(Tubes, FilletsAddCollarsAtForksOnlyAndKeepTheMeshClosed) {
  const skeleton::Skeleton tree = small_tree();
  tubes::TubeSettings plain;
  plain.grid.voxel_size = 0.004;
  tubes::TubeSettings collared = plain;
  collared.fillet = 0.01;
  const volume::LevelSet a = tubes::skeleton_to_level_set(tree, plain);
  const volume::LevelSet b = tubes::skeleton_to_level_set(tree, collared);
  EXPECT_GT(b.volume(), a.volume());
  const io::Mesh mesh = volume::level_set_to_mesh(b, {});
  const Topology topo = topology(mesh);
  EXPECT_EQ(topo.non_manifold_edges, 0u);
  EXPECT_EQ(topo.components, 1u);
  // Away from the forks (nodes 5 and 7 in both arms' parents), the surface is untouched.
  const Vec3d mid_trunk = (tree.positions[2] + tree.positions[3]) / 2.0 + Vec3d(0, 0, tree.radius[2]);
  EXPECT_NEAR(volume::sample_distance(a, mid_trunk), volume::sample_distance(b, mid_trunk), 1e-6);
}

TEST(MeshChecks, FindOpenEdgesNonManifoldEdgesPiecesAndGenus) {
  const io::Mesh torus = test::torus_mesh(1.0, 0.3, 24, 12);
  meshing::MeshReport r = meshing::check_mesh(torus, true);
  EXPECT_TRUE(r.closed_manifold());
  EXPECT_EQ(r.genus(), 1);
  EXPECT_FALSE(r.self_intersects);
  io::Mesh open = torus;
  open.triangles.pop_back();
  EXPECT_EQ(meshing::check_mesh(open, false).boundary_edges, 3u);
  io::Mesh fin = torus;  // a third face on an existing edge
  const auto& t = torus.triangles[0];
  fin.positions.push_back(Vec3f(0, 5, 0));
  fin.triangles.push_back({t[0], t[1], static_cast<std::uint32_t>(fin.positions.size() - 1)});
  EXPECT_EQ(meshing::check_mesh(fin, false).non_manifold_edges, 1u);
  const io::Mesh shifted = test::torus_mesh(1.0, 0.3, 24, 12, Vec3d(5, 0, 0));
  const io::Mesh two = io::merge_meshes({&torus, &shifted});
  EXPECT_EQ(meshing::check_mesh(two, false).components, 2u);
  const io::Mesh crossing = test::torus_mesh(1.0, 0.3, 24, 12, Vec3d(0.5, 0, 0));
  EXPECT_TRUE(meshing::check_mesh(io::merge_meshes({&torus, &crossing}), true).self_intersects);
}

TEST(Decimate, MeetsTheBudgetAndKeepsTheTreeClosedAndItsVolume) {
  const skeleton::Skeleton tree = small_tree();
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.004;
  const io::Mesh full = volume::level_set_to_mesh(tubes::skeleton_to_level_set(tree, settings), {});
  const std::size_t budget = full.triangles.size() / 5;
  const io::Mesh fewer = meshing::decimate(full, budget);
  EXPECT_LE(fewer.triangles.size(), budget + 2);
  EXPECT_GT(fewer.triangles.size(), budget / 2);
  const meshing::MeshReport report = meshing::check_mesh(fewer, false);
  EXPECT_TRUE(report.closed_manifold());
  EXPECT_EQ(report.components, 1u);
  EXPECT_EQ(report.genus(), 0);
  EXPECT_NEAR(report.volume / test::signed_volume(full), 1.0, 0.02);
  // No vertex is thrown off the surface: all stay in the full mesh's box, one voxel wider.
  Vec3f lo(1e30f), hi(-1e30f);
  for (const Vec3f& p : full.positions) lo = Vec3f(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)), hi = Vec3f(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
  for (const Vec3f& p : fewer.positions) {
    ASSERT_TRUE(p.x > lo.x - 0.004f && p.y > lo.y - 0.004f && p.z > lo.z - 0.004f && p.x < hi.x + 0.004f && p.y < hi.y + 0.004f && p.z < hi.z + 0.004f);
  }
}

TEST(BarkUvs, RunAlongTheBranchAndAroundIt) {
  skeleton::Skeleton s;
  s.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  s.add_node(Vec3d(0, 0.5, 0), 0, false, 0, 1);
  s.add_node(Vec3d(0, 1.0, 0), 1, false, 0, 2);
  s.radius = {0.1f, 0.1f, 0.1f};
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.01;
  io::Mesh mesh = volume::level_set_to_mesh(tubes::skeleton_to_level_set(s, settings), {});
  const double tile = 0.1;
  tubes::bark_uvs(s, mesh, tile);
  ASSERT_EQ(mesh.uvs.size(), mesh.positions.size());
  double sum_cos = 0, sum_sin = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    if (p.y < 0.05f || p.y > 0.95f) continue;  // the cylinder, not the end caps
    EXPECT_NEAR(mesh.uvs[i].y, p.y / tile, 1e-3);
    // u in radians around the axis, offset by the frame's fixed starting angle.
    const double offset = mesh.uvs[i].x * tile / 0.1 - std::atan2(p.x, p.z);
    sum_cos += std::cos(offset), sum_sin += std::sin(offset);
    ++count;
  }
  ASSERT_GT(count, 1000u);
  // Every vertex has the same offset, up to whole turns: u follows the azimuth exactly.
  EXPECT_GT(std::hypot(sum_cos, sum_sin) / static_cast<double>(count), 0.999);
}

TEST(Tubes, RelaxingThinTwigsKeepsEveryVertexBesideThem) {
  // Twigs at the min_twig_voxels floor, at many angles: across them the one-voxel central
  // differences nearly cancel, so the gradient is weak and a Newton step by distance / |g|^2
  // once threw vertices metres away.
  skeleton::Skeleton s;
  s.add_node(Vec3d(0, 0, 0), -1, false, 0, 0);
  RandomStream random(5, "twigs");
  for (int i = 0; i < 40; ++i) {
    const Vec3d d = Vec3d(random.uniform(-1, 1), random.uniform(-0.2, 1), random.uniform(-1, 1)).normalized();
    const std::int32_t a = s.add_node(d * 0.02, 0, false, 0, 1);
    s.add_node(d * 0.3 + Vec3d(random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.05)), a, false, 0, 2);
  }
  s.radius.assign(s.size(), 0.001f);
  s.radius[0] = 0.01f;
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.004;
  volume::MeshingSettings meshing;
  meshing.relax = 4;
  const io::Mesh mesh = volume::level_set_to_mesh(tubes::skeleton_to_level_set(s, settings), meshing);
  ASSERT_GT(mesh.positions.size(), 1000u);
  double worst = 0.0;
  for (const Vec3f& p : mesh.positions) {
    double d = 1e30;
    for (std::size_t i = 1; i < s.size(); ++i) {
      const auto q = static_cast<std::size_t>(s.parent[i]);
      d = std::min(d, tubes::round_cone_distance(Vec3d(p), s.positions[q], s.positions[i], std::max(s.radius[q], 0.003f),
                                                  std::max(s.radius[i], 0.003f)));
    }
    worst = std::max(worst, d);
  }
  EXPECT_LT(worst, 2 * 0.004) << "a vertex " << worst / 0.004 << " voxels off the twigs";
}
