// Level sets against analytic answers, and meshes that are not clean.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "meshing/soup_repair.h"
#include "sampling/scatter.h"
#include "volume/mesh_to_volume.h"
#include "volume/operations.h"
#include "volume/primitives.h"
#include "volume/shapes.h"

using namespace scatree;

namespace {

volume::GridSpec grid(double voxel_size) {
  volume::GridSpec spec;
  spec.voxel_size = voxel_size;
  spec.half_width = 3;
  return spec;
}

double relative_error(double got, double want) { return std::fabs(got - want) / want; }

}  // namespace

TEST(Primitives, VolumesAreWithinOnePercentOfTheAnalyticValue) {
  const double vs = 0.025;
  EXPECT_LT(relative_error(volume::make_sphere(Vec3d(0.3, -0.2, 1), 1.0, grid(vs)).volume(), 4.0 / 3.0 * M_PI), 0.01);
  EXPECT_LT(relative_error(volume::make_box(Vec3d(0), Vec3d(1.0, 2.0, 0.5), grid(vs)).volume(), 1.0), 0.01);
  EXPECT_LT(relative_error(volume::make_cone(Vec3d(0), 0.8, 2.0, grid(vs)).volume(), M_PI * 0.64 * 2.0 / 3.0), 0.01);
  EXPECT_LT(relative_error(volume::make_torus(Vec3d(0), 1.0, 0.3, grid(vs)).volume(), 2 * M_PI * M_PI * 1.0 * 0.09), 0.01);
}

TEST(Primitives, DistancesAreExactInTheBand) {
  const volume::LevelSet torus = volume::make_torus(Vec3d(0, 1, 0), 1.0, 0.3, grid(0.02));
  for (const Vec3d& p : {Vec3d(1.0, 1.0, 0.0), Vec3d(1.25, 1.0, 0.0), Vec3d(0, 1.05, -0.7), Vec3d(0.9, 1.2, 0.1)}) {
    // Deeper than the band, the field holds minus the band's half width.
    const double exact = std::clamp(volume::torus_distance(p, Vec3d(0, 1, 0), 1.0, 0.3), -torus.half_width(), torus.half_width());
    EXPECT_NEAR(volume::sample_distance(torus, p), exact, 0.004) << p;
  }
  const volume::LevelSet cone = volume::make_cone(Vec3d(0), 1.0, 2.0, grid(0.02));
  EXPECT_LT(volume::sample_distance(cone, Vec3d(0, 0.5, 0)), 0.0);
  EXPECT_GT(volume::sample_distance(cone, Vec3d(0.9, 1.9, 0)), 0.0);
}

TEST(Primitives, TheVoxelBudgetRefusesBeforeAllocating) {
  volume::GridSpec spec = grid(0.001);
  spec.max_voxels = 1'000'000;
  try {
    volume::make_sphere(Vec3d(0), 1.0, spec);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("over the budget of 1000000"), std::string::npos) << e.what();
  }
}

// A shape past the 2^30 voxels a level set can index is refused before anything is allocated: its
// grid coordinates would wrap (a small sphere 1e6 units out at voxel 1e-4 came out empty).
TEST(Primitives, ShapesPastTheGridsReachAreRefused) {
  auto refused = [](const std::function<void()>& make) {
    try {
      make();
      return std::string("(made)");
    } catch (const RuntimeError& e) {
      return std::string(e.what());
    }
  };
  const std::string sphere = refused([] { volume::make_sphere(Vec3d(1e6, 0, 0), 0.01, grid(1e-4)); });
  EXPECT_NE(sphere.find("reaches 1000000"), std::string::npos) << sphere;
  EXPECT_NE(sphere.find("voxels from the origin, past the 1073741824 its grid can reach"), std::string::npos) << sphere;
  io::Mesh tetra;
  tetra.positions = {Vec3f(0, 0, -1e6f), Vec3f(0.01f, 0, -1e6f), Vec3f(0, 0.01f, -1e6f), Vec3f(0, 0, 0.01f - 1e6f)};
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  volume::MeshToVolumeSettings settings;
  settings.grid = grid(1e-4);
  const std::string mesh = refused([&] { volume::mesh_to_level_set(tetra, settings); });
  EXPECT_NE(mesh.find("the mesh's level set reaches"), std::string::npos) << mesh;
  // Moved out of reach: refused at once, where resampling ran on for minutes, deaf to Ctrl-C.
  const volume::LevelSet near = volume::make_sphere(Vec3d(0), 0.01, grid(1e-4));
  const std::string moved = refused([&] { volume::transform_level_set(near, compose_transform(Vec3d(1e6, 0, 0), Vec3d(0), Vec3d(1))); });
  EXPECT_NE(moved.find("the transformed level set reaches"), std::string::npos) << moved;
  // Within reach, the same sphere is made, and moved.
  EXPECT_GT(volume::make_sphere(Vec3d(1e4, 0, 0), 0.01, grid(1e-4)).active_voxels(), 0u);
  EXPECT_GT(volume::transform_level_set(near, compose_transform(Vec3d(1e4, 0, 0), Vec3d(0), Vec3d(1))).active_voxels(), 0u);
}

TEST(Operations, CsgReshapeAndTransformKeepAnalyticVolumes) {
  const double vs = 0.025;
  const auto a = volume::make_sphere(Vec3d(-1.5, 0, 0), 1.0, grid(vs));
  const auto b = volume::make_sphere(Vec3d(1.5, 0, 0), 0.5, grid(vs));
  const double va = 4.0 / 3.0 * M_PI, vb = 4.0 / 3.0 * M_PI * 0.125;
  EXPECT_LT(relative_error(volume::combine({a, b}, volume::CsgOperation::kUnion).volume(), va + vb), 0.01);
  const auto box = volume::make_box(Vec3d(0), Vec3d(3), grid(vs));
  const auto hole = volume::make_sphere(Vec3d(0), 1.0, grid(vs));
  EXPECT_LT(relative_error(volume::combine({box, hole}, volume::CsgOperation::kSubtract).volume(), 27.0 - va), 0.01);
  EXPECT_LT(relative_error(volume::combine({box, hole}, volume::CsgOperation::kIntersect).volume(), va), 0.01);
  const auto grown = volume::reshape(hole, volume::ReshapeOperation::kDilate, 0.2);
  EXPECT_LT(relative_error(grown.volume(), 4.0 / 3.0 * M_PI * std::pow(1.2, 3)), 0.015);
  const auto shrunk = volume::reshape(hole, volume::ReshapeOperation::kOffset, -0.2);
  EXPECT_LT(relative_error(shrunk.volume(), 4.0 / 3.0 * M_PI * std::pow(0.8, 3)), 0.015);
  const auto moved = volume::transform_level_set(hole, compose_transform(Vec3d(2, 0, 0), Vec3d(0, 30, 0), Vec3d(2)));
  EXPECT_LT(relative_error(moved.volume(), va * 8), 0.015);
  EXPECT_NEAR(volume::sample_distance(moved, Vec3d(2, 0, 0)), -moved.half_width(), 1e-6);  // deep inside
  EXPECT_NEAR(volume::sample_distance(moved, Vec3d(4, 0, 0)), 0.0, 0.02);
  EXPECT_NEAR(moved.voxel_size(), 2 * vs, 1e-9);
  const auto smoothed = volume::smooth(hole, volume::SmoothFilter::kMean, 1, 2);
  EXPECT_LT(relative_error(smoothed.volume(), va), 0.02);
}

namespace {

struct Case {
  const char* name;
  io::Mesh mesh;   // what is voxelized
  io::Mesh truth;  // the closed surface(s) that say what inside is
};

std::vector<Case> dirty_meshes() {
  std::vector<Case> cases;
  const io::Mesh closed = test::torus_mesh(1.0, 0.4, 96, 48);
  cases.push_back({"closed", closed, closed});
  io::Mesh holes = closed;
  holes.triangles.clear();
  for (std::size_t f = 0; f < closed.triangles.size(); ++f) {
    if ((f * 2654435761u) % 100 >= 5) holes.triangles.push_back(closed.triangles[f]);  // 5% deleted
  }
  cases.push_back({"holes", holes, closed});
  io::Mesh flipped = closed;
  for (auto& t : flipped.triangles) std::swap(t[1], t[2]);
  cases.push_back({"flipped", flipped, closed});
  const io::Mesh second = test::torus_mesh(0.8, 0.35, 80, 40, Vec3d(0.7, 0.2, 0));
  const io::Mesh both = io::merge_meshes({&closed, &second});
  cases.push_back({"overlapping", both, both});
  return cases;
}

}  // namespace

TEST(MeshToVolume, DirtyMeshesStillGiveTheSolidAndItsPointsLieInside) {
  const double vs = 0.02;
  for (const Case& c : dirty_meshes()) {
    SCOPED_TRACE(c.name);
    volume::MeshToVolumeSettings settings;
    settings.grid = grid(vs);
    volume::MeshToVolumeReport report;
    const volume::LevelSet solid = volume::mesh_to_level_set(c.mesh, settings, &report);
    sampling::ScatterSettings scatter;
    scatter.count = 3000;
    const io::PointCloud points = sampling::scatter(solid, scatter, 11);
    ASSERT_EQ(points.size(), 3000u);
    int inside = 0;
    for (const Vec3f& p : points.positions) {
      const double w = std::fabs(test::winding_number(c.truth, Vec3d(p)));
      if (w >= 0.5) {
        ++inside;
      } else {
        // A point the winding number calls outside may only be a voxel's breadth out; across a
        // hole, where the vote caps the solid, two.
        const double slack = std::string(c.name) == "holes" ? 2 * vs : vs;
        EXPECT_LT(test::distance_to_mesh(c.truth, Vec3d(p)), slack) << p;
      }
    }
    EXPECT_GE(inside, 2985);
    if (std::string(c.name) != "overlapping") {
      EXPECT_LT(relative_error(solid.volume(), 2 * M_PI * M_PI * 1.0 * 0.16), 0.02);
    }
    if (std::string(c.name) == "holes") {
      EXPECT_GT(report.ambiguous_voxels, 0u);
    } else {
      EXPECT_EQ(report.ambiguous_voxels, 0u);
    }
  }
}

TEST(MeshToVolume, ShellHoldsTheSurfaceOfAnOpenSheet) {
  io::Mesh sheet;
  sheet.positions = {Vec3f(-1, 0, -1), Vec3f(1, 0, -1), Vec3f(1, 0, 1), Vec3f(-1, 0, 1)};
  sheet.triangles = {{0, 2, 1}, {0, 3, 2}};
  volume::MeshToVolumeSettings settings;
  settings.grid = grid(0.02);
  settings.shell = true;
  settings.thickness = 0.1;
  const volume::LevelSet shell = volume::mesh_to_level_set(sheet, settings);
  EXPECT_LT(volume::sample_distance(shell, Vec3d(0, 0.02, 0)), 0.0);
  EXPECT_NEAR(volume::sample_distance(shell, Vec3d(0, 0.05, 0)), 0.0, 0.002);
  EXPECT_GT(volume::sample_distance(shell, Vec3d(0, 0.08, 0)), 0.0);
  // A slab, half cylinders along the four edges, and a sphere's worth of corners.
  const double r = 0.05;
  EXPECT_LT(relative_error(shell.volume(), 4 * 2 * r + 8 * M_PI * r * r / 2 + 4.0 / 3.0 * M_PI * r * r * r), 0.01);
}

TEST(SoupRepair, InconsistentAndInwardFacesAreTurnedOutward) {
  io::Mesh mesh = test::torus_mesh(1.0, 0.4, 48, 24);
  const double volume = test::signed_volume(mesh);
  for (std::size_t f = 0; f < mesh.triangles.size(); f += 7) std::swap(mesh.triangles[f][1], mesh.triangles[f][2]);
  io::Mesh inward = mesh;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  meshing::SoupRepairReport report;
  const io::Mesh fixed = meshing::repair_soup(inward, &report);
  EXPECT_EQ(report.components, 1u);
  EXPECT_NEAR(test::signed_volume(fixed), volume, 1e-6 * volume);
}
