// The fast winding number against the exact sum, and the solid of an open scan: a lumpy ball
// with four large caps cut away, judged by an independent brute-force winding number.
#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <random>
#include <sstream>

#include "core/error.h"
#include "sampling/scatter.h"
#include "volume/mesh_to_volume.h"
#include "volume/shapes.h"
#include "volume/winding.h"

using namespace scatree;

namespace {

struct Cap {
  Vec3d direction;
  double cos_half_angle;
};

// Removes every triangle whose centroid's direction from the origin falls in a cap.
io::Mesh cut_caps(const io::Mesh& closed, const std::vector<Cap>& caps, double* removed_area_fraction) {
  io::Mesh holed = closed;
  holed.triangles.clear();
  double total = 0, removed = 0;
  for (const io::Triangle& t : closed.triangles) {
    const Vec3d a(closed.positions[t[0]]), b(closed.positions[t[1]]), c(closed.positions[t[2]]);
    const double area = ((b - a) % (c - a)).length() / 2;
    const Vec3d direction = ((a + b + c) / 3.0).normalized();
    bool cut = false;
    for (const Cap& cap : caps) cut = cut || (direction ^ cap.direction.normalized()) > cap.cos_half_angle;
    total += area;
    if (cut) {
      removed += area;
    } else {
      holed.triangles.push_back(t);
    }
  }
  *removed_area_fraction = removed / total;
  return holed;
}

io::Mesh open_scan(double* removed_area_fraction) {
  // Caps of about 7%, 5%, 4% and 4% of a sphere's area; one faces +X, two nearly face each other.
  return cut_caps(test::blob_mesh(1.0, 5),
                  {{Vec3d(1, 0, 0), 0.86}, {Vec3d(-0.3, 0.9, 0.3), 0.90}, {Vec3d(0.2, -0.95, 0.1), 0.92},
                   {Vec3d(-0.5, -0.2, -0.85), 0.92}},
                  removed_area_fraction);
}

volume::MeshToVolumeSettings solid_settings(double voxel_size) {
  volume::MeshToVolumeSettings settings;
  settings.grid.voxel_size = voxel_size;
  settings.grid.half_width = 3;
  return settings;
}

// The share of `count` scattered points that the brute-force winding number puts inside.
double inside_fraction(const io::Mesh& mesh, const volume::LevelSet& solid, std::uint64_t count) {
  sampling::ScatterSettings scatter;
  scatter.count = count;
  const io::PointCloud points = sampling::scatter(solid, scatter, 17);
  std::vector<char> inside(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) inside[i] = test::winding_number(mesh, Vec3d(points.positions[i])) > 0.5;
  });
  std::size_t n = 0;
  for (char in : inside) n += in;
  return static_cast<double>(n) / static_cast<double>(points.size());
}

std::string saved(const volume::LevelSet& level_set) {
  std::ostringstream out;
  level_set.save(out);
  return out.str();
}

}  // namespace

TEST(WindingNumber, FastAgreesWithTheExactSumNearAndFar) {
  double removed = 0;
  const io::Mesh mesh = open_scan(&removed);
  const volume::WindingNumber winding(mesh);
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> coordinate(-1.6, 1.6);
  double worst = 0, sum = 0;
  const int samples = 2000;
  for (int i = 0; i < samples; ++i) {
    const Vec3d p(coordinate(random), coordinate(random), coordinate(random));
    const double fast = winding.at(p), exact = test::winding_number(mesh, p);
    EXPECT_NEAR(winding.exact_at(p), exact, 1e-9);
    worst = std::max(worst, std::fabs(fast - exact));
    sum += std::fabs(fast - exact);
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(sum / samples, 1e-3);
  // A closed mesh: one inside, zero outside.
  const volume::WindingNumber closed(test::blob_mesh(1.0, 3));
  EXPECT_NEAR(closed.at(Vec3d(0.1, 0.2, -0.1)), 1.0, 5e-3);
  EXPECT_NEAR(closed.at(Vec3d(2.0, 0.3, 0.4)), 0.0, 5e-3);
  EXPECT_NEAR(closed.at(Vec3d(0.0, -9.0, 0.0)), 0.0, 1e-6);
}

// The batch evaluation that settles voxels: against the exact sum, near the surface (where the
// triangles' solid angles are summed as one complex product) and away from it, and each value
// independent of which other points share the batch.
TEST(WindingNumber, ABatchAgreesWithTheExactSumAndIgnoresItsNeighbours) {
  double removed = 0;
  const io::Mesh mesh = open_scan(&removed);
  const volume::WindingNumber winding(mesh);
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<std::size_t> vertex(0, mesh.positions.size() - 1);
  const double side = 0.08;  // about four voxels of the solid tests below
  double worst = 0, sum = 0;
  int samples = 0;
  for (int box = 0; box < 40; ++box) {
    // Half the boxes straddle the surface at a vertex, half lie anywhere around the mesh.
    const Vec3d centre = box % 2 ? Vec3d(mesh.positions[vertex(random)])
                                 : Vec3d(3.2 * unit(random) - 1.6, 3.2 * unit(random) - 1.6, 3.2 * unit(random) - 1.6);
    const Vec3d lo = centre - Vec3d(side / 2), hi = centre + Vec3d(side / 2);
    std::vector<Vec3d> points(volume::WindingNumber::kMaxBatch);
    for (Vec3d& p : points) p = lo + Vec3d(unit(random), unit(random), unit(random)) * side;
    std::vector<double> all(points.size()), few(8);
    winding.at(points.data(), points.size(), lo, hi, all.data());
    winding.at(points.data() + 20, few.size(), lo, hi, few.data());
    for (std::size_t i = 0; i < few.size(); ++i) EXPECT_EQ(few[i], all[20 + i]);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double error = std::fabs(all[i] - test::winding_number(mesh, points[i]));
      worst = std::max(worst, error);
      sum += error;
      ++samples;
    }
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_LT(sum / samples, 1e-3);
  EXPECT_THROW(winding.at(nullptr, volume::WindingNumber::kMaxBatch + 1, Vec3d(0.0), Vec3d(0.0), nullptr), RuntimeError);
}

TEST(MeshToVolume, AnOpenScanWithLargeHolesKeepsItsPointsInside) {
  double removed = 0;
  const io::Mesh closed = test::blob_mesh(1.0, 5);
  ASSERT_GT(test::signed_volume(closed), 0);
  const io::Mesh mesh = open_scan(&removed);
  EXPECT_GT(removed, 0.10);
  EXPECT_LT(removed, 0.25);
  const std::uint64_t count = 3000;

  volume::MeshToVolumeSettings settings = solid_settings(0.02);
  volume::MeshToVolumeReport report;
  const double settled = inside_fraction(mesh, volume::mesh_to_level_set(mesh, settings, &report), count);
  settings.winding_number_settles_disputes = false;
  const double majority = inside_fraction(mesh, volume::mesh_to_level_set(mesh, settings), count);
  RecordProperty("removed_area_percent", std::to_string(100 * removed));
  RecordProperty("inside_percent_vote_majority", std::to_string(100 * majority));
  RecordProperty("inside_percent_winding_number", std::to_string(100 * settled));
  std::printf("holes: %.1f%% of the area; inside by the winding number: majority vote %.2f%%, settled %.2f%% (%llu of %llu voxels disputed)\n",
              100 * removed, 100 * majority, 100 * settled, static_cast<unsigned long long>(report.ambiguous_voxels),
              static_cast<unsigned long long>(report.classified_voxels));
  EXPECT_GT(report.ambiguous_voxels, 0u);
  EXPECT_GE(settled, 0.999);  // 0.98 is issue 17.5's target; the winding number does better
  EXPECT_LT(majority, 0.98);  // what issue 17.5 was about
}

TEST(MeshToVolume, TheSettledSolidIsTheSameAtAnyThreadCount) {
  double removed = 0;
  const io::Mesh mesh = open_scan(&removed);
  std::string one, two;
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
    one = saved(volume::mesh_to_level_set(mesh, solid_settings(0.03)));
  }
  {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, 3);
    two = saved(volume::mesh_to_level_set(mesh, solid_settings(0.03)));
  }
  EXPECT_EQ(one, two);
}
