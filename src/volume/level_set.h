// A narrow-band signed distance field (negative inside), behind a handle that keeps OpenVDB's
// headers out of everything that only passes level sets around. Immutable and cheap to copy.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>

#include "core/math.h"

namespace scatree::volume {

struct Bounds {
  Vec3d min{0.0};
  Vec3d max{0.0};
  bool valid = false;
};

// How finely and how far to sample: voxel size in world units, narrow-band half width in
// voxels, and the budget a grid may not exceed (counted over its bounding box, before any
// allocation).
struct GridSpec {
  double voxel_size = 0.05;
  int half_width = 3;
  std::uint64_t max_voxels = 2'000'000'000ULL;
};

class LevelSet {
 public:
  struct Grid;  // an openvdb::FloatGrid, see level_set_grid.h

  LevelSet() = default;
  explicit LevelSet(std::shared_ptr<const Grid> grid) : grid_(std::move(grid)) {}

  double voxel_size() const;
  double half_width() const;  // world units
  std::uint64_t active_voxels() const;
  Bounds bounds() const;  // of the active voxels, in world units
  double volume() const;  // enclosed volume, world units cubed
  const Grid& grid() const { return *grid_; }

  void save(std::ostream& out) const;
  static LevelSet load(std::istream& in);

 private:
  std::shared_ptr<const Grid> grid_;
};

// The signed distance at a world position, trilinearly interpolated; for tests and sampling.
double sample_distance(const LevelSet& level_set, const Vec3d& position);

// Throws RuntimeError when a box of `dimensions` voxels exceeds the budget.
void check_voxel_budget(double nx, double ny, double nz, std::uint64_t max_voxels, const std::string& what);

// The farthest a level set's voxels may lie from the origin, in voxels along an axis: OpenVDB
// indexes them with 32-bit integers, and its node arithmetic needs room above.
constexpr double kFarthestVoxel = 1073741824.0;  // 2^30
// Throws RuntimeError, before anything is allocated, when the box [lo, hi] grown by `margin`
// (world units) reaches farther than `farthest` voxels of `voxel_size` from the origin; otherwise a
// grid's integer coordinates would wrap, and the level set come out empty or elsewhere.
void check_voxel_reach(const Vec3d& lo, const Vec3d& hi, double margin, double voxel_size, const std::string& what,
                       double farthest = kFarthestVoxel);

}  // namespace scatree::volume
