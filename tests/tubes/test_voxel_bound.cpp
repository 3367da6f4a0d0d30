// The voxel budget (issue 18, item 2): skeleton_to_level_set's bound of its active voxels is never
// below the count the grid reports, on randomized skeletons, and stays within 2.5x of it on grown
// trees. Its pieces are checked against brute force: the cap intersection by counting directions,
// one round cone's band by sampling points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/random.h"
#include "sca/growth.h"
#include "skeleton/skeleton.h"
#include "tubes/tubes.h"
#include "tubes/voxel_bound.h"
#include "support/ball_points.h"
#include "support/grow_from.h"

using namespace scatree;

namespace {

Vec3d random_unit(RandomStream& r) {
  while (true) {
    const Vec3d q(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
    const double l = q.length();
    if (l > 0.05 && l <= 1.0) return q / l;
  }
}

// A random small skeleton in voxel units scaled by `voxel`: chains that bend (some sharply, some
// turning back), forks of up to four children, lone roots, zero-length segments and segments whose
// spheres contain one another, radii from below the twig floor to ten voxels.
skeleton::Skeleton random_skeleton(RandomStream& r, double voxel) {
  skeleton::Skeleton s;
  const int roots = 1 + static_cast<int>(r.uniform_int(3));
  const int nodes = 2 + static_cast<int>(r.uniform_int(40));
  std::vector<Vec3d> heading;
  for (int k = 0; k < nodes; ++k) {
    std::int32_t parent = -1;
    if (k >= roots) {
      // Mostly the newest node (a chain), sometimes any earlier one (a fork).
      parent = r.uniform() < 0.7 ? k - 1 : static_cast<std::int32_t>(r.uniform_int(static_cast<std::uint64_t>(k)));
    }
    Vec3d position(r.uniform(-20, 20), r.uniform(-20, 20), r.uniform(-20, 20));
    Vec3d direction = random_unit(r);
    if (parent >= 0) {
      const Vec3d& from = heading[static_cast<std::size_t>(parent)];
      const double bend = r.uniform();
      direction = bend < 0.6 ? (from + direction * r.uniform(0.0, 0.6)).normalized() : direction;
      const double step = r.uniform() < 0.05 ? 0.0 : r.uniform(0.3, 16.0);
      position = s.positions[static_cast<std::size_t>(parent)] / voxel + direction * step;
    }
    heading.push_back(direction);
    s.add_node(position * voxel, parent, false, 0, k);
  }
  s.trees = 1;
  s.radius.resize(s.size());
  for (float& radius : s.radius) {
    const double pick = r.uniform();
    radius = static_cast<float>(voxel * (pick < 0.3 ? r.uniform(0.1, 1.0) : pick < 0.8 ? r.uniform(0.75, 3.0) : r.uniform(3.0, 10.0)));
  }
  return s;
}

// A grown tree: the workload of bench_tubes, a quarter of the points.
skeleton::Skeleton grown_tree() {
  const io::PointCloud points = test::ball_points(500, Vec3d(0, 0, 1.5), 1.0, 1, 0.3f, 0.04f);
  sca::GrowthSettings settings;
  settings.segment_length = 0.02;
  skeleton::PipeSettings pipe;
  pipe.tip_radius = 0.002;
  pipe.exponent = 2.5;
  return skeleton::pipe_radii(test::grow_from(points, Vec3d(0, 0, 0.4), settings), pipe);
}

}  // namespace

TEST(VoxelBound, CapIntersectionAreaMatchesCountedDirections) {
  // 400k directions on a Fibonacci spiral: each carries 4 pi / N steradians.
  constexpr int kDirections = 400000;
  std::vector<Vec3d> directions;
  directions.reserve(kDirections);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < kDirections; ++k) {
    const double z = 1.0 - (k + 0.5) * 2.0 / kDirections, ring = std::sqrt(1.0 - z * z);
    directions.emplace_back(ring * std::cos(golden * k), ring * std::sin(golden * k), z);
  }
  RandomStream r(7, "caps");
  for (int k = 0; k < 120; ++k) {
    const Vec3d c1 = random_unit(r);
    // Some pairs nearly opposite or nearly equal (the joints of a run, a cap beside itself).
    const double kind = r.uniform();
    const Vec3d c2 = kind < 0.25 ? (-c1 + random_unit(r) * 0.1).normalized()
                     : kind < 0.4 ? (c1 + random_unit(r) * 0.05).normalized()
                                  : random_unit(r);
    const double s1 = r.uniform(-1, 1), s2 = kind < 0.4 ? r.uniform(-0.3, 0.3) : r.uniform(-1, 1);
    std::size_t inside = 0;
    for (const Vec3d& u : directions) inside += (u ^ c1) >= s1 && (u ^ c2) >= s2;
    const double counted = 4.0 * kPi * static_cast<double>(inside) / kDirections;
    EXPECT_NEAR(tubes::cap_intersection_area(c1, s1, c2, s2), counted, 2e-3) << k;
  }
}

TEST(VoxelBound, OneRoundConesBandIsItsSideBandAndItsTwoCaps) {
  // For one segment the pieces do not overlap: side band plus both end spheres' sectors is the
  // band's volume exactly, here against 2M points sampled in the band's box.
  RandomStream r(11, "one cone");
  for (int k = 0; k < 12; ++k) {
    const Vec3d a(0.0), b = random_unit(r) * r.uniform(0.2, 3.0);
    const double ra = r.uniform(0.05, 1.0), rb = k % 3 == 0 ? ra : r.uniform(0.05, 1.0);
    const double inner = r.uniform(0.05, 0.6), outer = r.uniform(0.05, 0.6);
    double volume = tubes::side_band_volume(a, b, ra, rb, inner, outer);
    const double length = (b - a).length(), rr = ra - rb;
    const bool degenerate = length <= std::fabs(rr);
    auto sector = [&](double radius, double cap_area) {
      const double out = radius + outer, in = std::max(radius - inner, 0.0);
      return cap_area / 3.0 * (out * out * out - in * in * in);
    };
    if (degenerate) {
      volume += sector(std::max(ra, rb), 4.0 * kPi);
    } else {
      volume += sector(rb, 2.0 * kPi * (1.0 - rr / length)) + sector(ra, 2.0 * kPi * (1.0 + rr / length));
    }
    const double reach = std::max(ra, rb) + outer;
    const Vec3d lo(std::min(a.x, b.x) - reach, std::min(a.y, b.y) - reach, std::min(a.z, b.z) - reach);
    const Vec3d hi(std::max(a.x, b.x) + reach, std::max(a.y, b.y) + reach, std::max(a.z, b.z) + reach);
    constexpr int kSamples = 2000000;
    std::size_t in_band = 0;
    for (int n = 0; n < kSamples; ++n) {
      const Vec3d p(r.uniform(lo.x, hi.x), r.uniform(lo.y, hi.y), r.uniform(lo.z, hi.z));
      const double d = tubes::round_cone_distance(p, a, b, ra, rb);
      in_band += d > -inner && d < outer;
    }
    const double box = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
    const double sampled = box * static_cast<double>(in_band) / kSamples;
    const double sigma = box * std::sqrt(static_cast<double>(in_band)) / kSamples;
    EXPECT_NEAR(volume, sampled, 5 * sigma + 1e-9) << k << (degenerate ? " (one sphere)" : "");
  }
}

TEST(VoxelBound, ItsPiecesCoverTheBandOfTheUnionWithoutTheVoxelSlack) {
  // The proof's step 4 on its own, before voxels: the pieces' volume is at least the volume of
  // {-S < D < T} for the union's D, here sampled. Without the lattice's slack (the bound's
  // sqrt(3)/2 voxel) a missing or undersized piece would show.
  RandomStream r(9, "covering");
  double tightest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 40; ++k) {
    const skeleton::Skeleton s = random_skeleton(r, 1.0 / 16.0);
    std::vector<double> radius(s.radius.begin(), s.radius.end());
    const double voxel = 1.0 / 16.0;
    const int half_width = 1 + static_cast<int>(r.uniform_int(4));
    const double fillet = r.uniform() < 0.5 ? 0.0 : voxel * r.uniform(0.2, 4.0);
    const double h = 0.5 * std::sqrt(3.0) * voxel;
    const double inner = half_width * voxel + h, outer = half_width * voxel + 0.25 * fillet + h;
    const double bound = tubes::active_voxel_bound(s, radius, voxel, half_width, fillet) * voxel * voxel * voxel;
    auto distance = [&](const Vec3d& p) {
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < s.size(); ++i) {
        const std::int32_t up = s.parent[i];
        const std::size_t q = up < 0 ? i : static_cast<std::size_t>(up);
        d = std::min(d, tubes::round_cone_distance(p, s.positions[q], s.positions[i], radius[q], radius[i]));
      }
      return d;
    };
    Vec3d lo(1e30), hi(-1e30);
    const double reach = *std::max_element(radius.begin(), radius.end()) + outer;
    for (const Vec3d& p : s.positions) {
      lo = Vec3d(std::min(lo.x, p.x - reach), std::min(lo.y, p.y - reach), std::min(lo.z, p.z - reach));
      hi = Vec3d(std::max(hi.x, p.x + reach), std::max(hi.y, p.y + reach), std::max(hi.z, p.z + reach));
    }
    constexpr int kSamples = 120000;
    std::size_t in_band = 0;
    for (int n = 0; n < kSamples; ++n) {
      const double d = distance(Vec3d(r.uniform(lo.x, hi.x), r.uniform(lo.y, hi.y), r.uniform(lo.z, hi.z)));
      in_band += d > -inner && d < outer;
    }
    const double box = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
    const double sampled = box * static_cast<double>(in_band) / kSamples;
    const double sigma = box * std::sqrt(static_cast<double>(in_band)) / kSamples;
    EXPECT_GE(bound, sampled - 5 * sigma) << "skeleton " << k << ": " << s.size() << " nodes, bound / sampled " << bound / sampled;
    tightest = std::min(tightest, bound / sampled);
  }
  std::printf("pieces / sampled band volume at least %.3f\n", tightest);
}

TEST(VoxelBound, IsNeverBelowTheActiveVoxelsOnRandomSkeletons) {
  RandomStream r(5, "skeletons");
  double worst = 0.0, loosest = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double voxel = std::exp(r.uniform(std::log(1e-3), std::log(0.5)));
    const skeleton::Skeleton s = random_skeleton(r, voxel);
    tubes::TubeSettings settings;
    settings.grid.voxel_size = voxel * r.uniform(0.8, 1.25);  // radii and steps off the lattice
    settings.grid.half_width = 1 + static_cast<int>(r.uniform_int(5));
    settings.fillet = r.uniform() < 0.5 ? 0.0 : voxel * r.uniform(0.2, 6.0);
    settings.min_twig_voxels = r.uniform(0.25, 1.5);
    tubes::TubeReport report;
    const volume::LevelSet level_set = tubes::skeleton_to_level_set(s, settings, &report);
    const double active = static_cast<double>(level_set.active_voxels());
    ASSERT_GT(active, 0.0) << k;
    ASSERT_GE(report.voxel_bound, active) << "skeleton " << k << ": " << s.size() << " nodes, half width "
                                          << settings.grid.half_width << ", fillet " << settings.fillet / voxel << " voxels";
    worst = std::max(worst, active / report.voxel_bound);
    loosest = std::max(loosest, report.voxel_bound / active);
  }
  std::printf("active / bound at most %.3f; bound / active at most %.2f\n", worst, loosest);
}

TEST(VoxelBound, IsWithinTwoAndAHalfTimesTheActiveVoxelsOnAGrownTree) {
  const skeleton::Skeleton tree = grown_tree();
  ASSERT_GT(tree.size(), 1000u);
  for (double fillet : {0.0, 0.002}) {
    for (int half_width : {3, 2}) {
      tubes::TubeSettings settings;
      settings.grid.voxel_size = 0.0025;
      settings.grid.half_width = half_width;
      settings.fillet = fillet;
      tubes::TubeReport report;
      const double active = static_cast<double>(tubes::skeleton_to_level_set(tree, settings, &report).active_voxels());
      std::printf("fillet %.3f, half width %d: bound %.0f, active %.0f, %.3fx\n", fillet, half_width, report.voxel_bound,
                  active, report.voxel_bound / active);
      EXPECT_GE(report.voxel_bound, active);
      EXPECT_LE(report.voxel_bound, 2.5 * active);
    }
  }
}

TEST(VoxelBound, TheBudgetRefusesExactlyPastTheBound) {
  const skeleton::Skeleton tree = grown_tree();
  tubes::TubeSettings settings;
  settings.grid.voxel_size = 0.0025;
  tubes::TubeReport report;
  tubes::skeleton_to_level_set(tree, settings, &report);
  settings.grid.max_voxels = static_cast<std::uint64_t>(std::ceil(report.voxel_bound));
  EXPECT_NO_THROW(tubes::skeleton_to_level_set(tree, settings));
  settings.grid.max_voxels = static_cast<std::uint64_t>(std::floor(report.voxel_bound)) - 1;
  try {
    tubes::skeleton_to_level_set(tree, settings);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("active voxels, over the budget of"), std::string::npos) << e.what();
  }
}
