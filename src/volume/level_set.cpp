#include "volume/level_set.h"

#include <openvdb/io/Stream.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>

#include <cmath>
#include <mutex>

#include "core/error.h"
#include "core/text.h"
#include "volume/level_set_grid.h"

namespace scatree::volume {

void ensure_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

double LevelSet::voxel_size() const { return grid_->grid->voxelSize()[0]; }

double LevelSet::half_width() const { return grid_->grid->background(); }

std::uint64_t LevelSet::active_voxels() const { return grid_->grid->activeVoxelCount(); }

Bounds LevelSet::bounds() const {
  Bounds bounds;
  const openvdb::CoordBBox box = grid_->grid->evalActiveVoxelBoundingBox();
  if (box.empty()) return bounds;
  const openvdb::Vec3d lo = grid_->grid->indexToWorld(box.min());
  const openvdb::Vec3d hi = grid_->grid->indexToWorld(box.max());
  bounds.min = Vec3d(lo.x(), lo.y(), lo.z());
  bounds.max = Vec3d(hi.x(), hi.y(), hi.z());
  bounds.valid = true;
  return bounds;
}

double LevelSet::volume() const {
  if (grid_->grid->activeVoxelCount() == 0) return 0.0;
  return openvdb::tools::levelSetVolume(*grid_->grid, true);
}

void LevelSet::save(std::ostream& out) const {
  ensure_openvdb();
  openvdb::GridPtrVec grids = {grid_->grid};
  openvdb::io::Stream(out).write(grids);
}

LevelSet LevelSet::load(std::istream& in) {
  ensure_openvdb();
  openvdb::io::Stream stream(in);
  openvdb::GridPtrVecPtr grids = stream.getGrids();
  if (!grids || grids->size() != 1) throw RuntimeError("level set data holds no grid");
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(grids->front());
  if (!grid) throw RuntimeError("level set data is not a float grid");
  return wrap(grid);
}

double sample_distance(const LevelSet& level_set, const Vec3d& position) {
  const auto grid = grid_of(level_set);
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(
      grid->getConstAccessor(), grid->transform());
  return sampler.wsSample(openvdb::Vec3d(position.x, position.y, position.z));
}

void check_voxel_budget(double nx, double ny, double nz, std::uint64_t max_voxels, const std::string& what) {
  const double voxels = std::ceil(nx) * std::ceil(ny) * std::ceil(nz);
  if (!(voxels <= static_cast<double>(max_voxels))) {
    throw RuntimeError(what + " would span " + format_number(std::ceil(nx)) + " x " + format_number(std::ceil(ny)) +
                       " x " + format_number(std::ceil(nz)) + " = " + format_number(voxels) +
                       " voxels, over the budget of " + format_number(static_cast<double>(max_voxels)) +
                       " (--max-voxels); use a larger voxel size");
  }
}

}  // namespace scatree::volume
