#include "sampling/scatter.h"

#include <openvdb/tools/Interpolation.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/random.h"
#include "core/text.h"
#include "volume/level_set_grid.h"

namespace scatree::sampling {
namespace {

// A box of voxels that may hold points: an inside tile (every sample accepted) or a leaf
// (each sample tested against the distance).
struct Cell {
  openvdb::CoordBBox box;
  bool whole;
};

struct Region {
  std::vector<Cell> cells;
  std::vector<double> cumulative;  // voxel counts, running sum
};

bool in_region(float distance, const ScatterSettings& s) {
  if (!(distance < 0.0f)) return false;
  return s.mode == ScatterMode::kVolume || distance >= -s.thickness;
}

Region build_region(const openvdb::FloatGrid& grid, const ScatterSettings& settings) {
  Region region;
  const auto& tree = grid.tree();
  if (settings.mode == ScatterMode::kVolume) {
    auto tiles = tree.cbeginValueOff();
    tiles.setMaxDepth(openvdb::FloatTree::ValueOffCIter::LEAF_DEPTH - 1);
    for (; tiles; ++tiles) {
      if (*tiles < 0.0f) region.cells.push_back({tiles.getBoundingBox(), true});
    }
  }
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    bool any = false;
    for (auto v = leaf->cbeginValueAll(); v && !any; ++v) any = in_region(*v, settings);
    if (any) region.cells.push_back({leaf->getNodeBoundingBox(), false});
  }
  double total = 0.0;
  for (const Cell& cell : region.cells) {
    total += static_cast<double>(cell.box.volume());
    region.cumulative.push_back(total);
  }
  return region;
}

constexpr std::size_t kChunk = 4096;

// Candidates of chunk `c`, from a stream of their own, already tested against the region.
void draw_chunk(const openvdb::FloatGrid& grid, const Region& region, const ScatterSettings& settings,
                std::uint64_t seed, std::uint64_t c, std::vector<Vec3f>& out) {
  RandomStream random = RandomStream::substream(seed, c);
  // GridSampler keeps a pointer to the accessor: it must outlive the sampler (ASan found a temporary).
  const openvdb::FloatGrid::ConstAccessor accessor = grid.getConstAccessor();
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(accessor, grid.transform());
  const double total = region.cumulative.back();
  out.clear();
  for (std::size_t n = 0; n < kChunk; ++n) {
    const double pick = random.uniform() * total;
    const std::size_t index = static_cast<std::size_t>(
        std::upper_bound(region.cumulative.begin(), region.cumulative.end(), pick) - region.cumulative.begin());
    const Cell& cell = region.cells[std::min(index, region.cells.size() - 1)];
    const openvdb::Vec3d lo = cell.box.min().asVec3d() - openvdb::Vec3d(0.5);
    const openvdb::Vec3d extent = cell.box.extents().asVec3d();
    const openvdb::Vec3d index_position(lo.x() + random.uniform() * extent.x(), lo.y() + random.uniform() * extent.y(),
                                        lo.z() + random.uniform() * extent.z());
    if (!cell.whole && !in_region(static_cast<float>(sampler.isSample(index_position)), settings)) continue;
    const openvdb::Vec3d world = grid.indexToWorld(index_position);
    out.emplace_back(static_cast<float>(world.x()), static_cast<float>(world.y()), static_cast<float>(world.z()));
  }
}

// Dart throwing on a grid of cells a spacing wide: a candidate is kept when no kept point lies
// within `spacing`.
class SpacingGrid {
 public:
  explicit SpacingGrid(double spacing) : spacing_(spacing), inverse_(1.0 / spacing) {}
  bool try_add(const Vec3f& p) {
    const auto key = [&](const Vec3d& q) {
      return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(q.x * inverse_)),
                                         static_cast<std::int64_t>(std::floor(q.y * inverse_)),
                                         static_cast<std::int64_t>(std::floor(q.z * inverse_))};
    };
    const Vec3d q(p);
    const auto k = key(q);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(pack({k[0] + dx, k[1] + dy, k[2] + dz}));
          if (it == cells_.end()) continue;
          for (const Vec3f& other : it->second) {
            if ((Vec3d(other) - q).length2() < spacing_ * spacing_) return false;
          }
        }
    cells_[pack(k)].push_back(p);
    return true;
  }

 private:
  static std::uint64_t pack(const std::array<std::int64_t, 3>& k) {
    return (static_cast<std::uint64_t>(k[0] & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(k[1] & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(k[2] & 0x1FFFFF);
  }
  double spacing_;
  double inverse_;
  std::unordered_map<std::uint64_t, std::vector<Vec3f>> cells_;
};

}  // namespace

double region_volume(const volume::LevelSet& level_set, const ScatterSettings& settings) {
  if (settings.mode == ScatterMode::kVolume) return level_set.volume();
  const auto grid = volume::grid_of(level_set);
  std::uint64_t voxels = 0;
  for (auto v = grid->cbeginValueOn(); v; ++v) voxels += in_region(*v, settings);
  const double vs = level_set.voxel_size();
  return static_cast<double>(voxels) * vs * vs * vs;
}

io::PointCloud scatter(const volume::LevelSet& level_set, const ScatterSettings& settings, std::uint64_t seed) {
  volume::ensure_openvdb();
  const auto grid = volume::grid_of(level_set);
  if (settings.mode == ScatterMode::kSurface && settings.thickness > level_set.half_width() * 1.0001) {
    throw RuntimeError("the shell thickness " + format_number(settings.thickness) +
                       " is deeper than the level set's band (" + format_number(level_set.half_width()) +
                       " world units); raise the upstream half_width");
  }
  std::uint64_t count = settings.count;
  if (count == 0) {
    const double wanted = std::round(settings.density * region_volume(level_set, settings));
    if (!(wanted <= static_cast<double>(settings.max_points))) {
      throw RuntimeError("density " + format_number(settings.density) + " gives " + format_number(wanted) +
                         " points, over the budget of " + format_number(static_cast<double>(settings.max_points)));
    }
    count = static_cast<std::uint64_t>(wanted);
  }
  if (count > settings.max_points) {
    throw RuntimeError(format_number(static_cast<double>(count)) + " points is over the budget of " +
                       format_number(static_cast<double>(settings.max_points)));
  }
  io::PointCloud points;
  if (count == 0) return points;
  const Region region = build_region(*grid, settings);
  if (region.cells.empty()) throw RuntimeError("the level set has no inside to scatter points in");

  std::vector<Vec3f> kept;
  kept.reserve(count);
  SpacingGrid spacing(settings.min_spacing > 0 ? settings.min_spacing : 1.0);
  // Chunks are drawn in parallel batches and consumed in order, so the points are the same with
  // any number of threads. Spacing rejections give up after many candidates in a row fail.
  std::uint64_t next_chunk = 0;
  std::vector<std::vector<Vec3f>> batch(64);
  std::uint64_t empty_batches = 0;
  while (kept.size() < count) {
    throw_if_interrupted();
    const std::uint64_t remaining = count - kept.size();
    const std::size_t chunks = settings.min_spacing > 0
                                   ? batch.size()
                                   : std::min<std::size_t>(batch.size(), remaining / (kChunk / 2) + 1);
    tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t i) {
      draw_chunk(*grid, region, settings, seed, next_chunk + i, batch[i]);
    });
    next_chunk += chunks;
    bool any = false;
    std::size_t candidates = 0;
    const std::size_t kept_before = kept.size();
    for (std::size_t i = 0; i < chunks && kept.size() < count; ++i) {
      for (const Vec3f& p : batch[i]) {
        any = true;
        ++candidates;
        if (settings.min_spacing > 0 && !spacing.try_add(p)) continue;
        kept.push_back(p);
        if (kept.size() == count) break;
      }
    }
    // Dart throwing saturates: once a whole batch places almost nothing, the count cannot fit.
    if (settings.min_spacing > 0 && kept.size() < count && (kept.size() - kept_before) * 4000 < candidates) {
      throw RuntimeError("min_spacing " + format_number(settings.min_spacing) + " leaves room for about " +
                         std::to_string(kept.size()) + " points, not " + std::to_string(count));
    }
    empty_batches = any ? 0 : empty_batches + 1;
    if (empty_batches > 8) throw RuntimeError("the level set's inside is too thin to scatter points in");
  }
  points.reserve(count);
  for (const Vec3f& p : kept) points.push_back(p, settings.cloud);
  return points;
}

}  // namespace scatree::sampling
