// Attraction points from a level set: uniformly inside it, or in a shell under its surface,
// an exact count (or a density), optionally no two closer than a minimum spacing.
#pragma once

#include <cstdint>

#include "io/points.h"
#include "volume/level_set.h"

namespace scatree::sampling {

enum class ScatterMode { kVolume, kSurface };

struct ScatterSettings {
  ScatterMode mode = ScatterMode::kVolume;
  std::uint64_t count = 0;   // exact number of points, or 0 to use density
  double density = 0.0;      // points per world unit cubed, used when count is 0
  double thickness = 0.1;    // surface mode: depth of the shell under the surface, world units
  double min_spacing = 0.0;  // world units; 0 for plain uniform sampling
  std::uint64_t max_points = 100'000'000ULL;
  io::PointAttributes cloud;  // what every point of this cloud carries
};

// Deterministic for a given `seed` whatever the thread count. Throws RuntimeError for an empty
// region, a count over max_points, or a spacing too large to fit the count.
io::PointCloud scatter(const volume::LevelSet& level_set, const ScatterSettings& settings, std::uint64_t seed);

// The volume points would be drawn from (world units cubed).
double region_volume(const volume::LevelSet& level_set, const ScatterSettings& settings);

}  // namespace scatree::sampling
