#include "volume/distance_sampler.h"

#include <openvdb/tools/Interpolation.h>

#include "volume/level_set_grid.h"

namespace scatree::volume {

struct DistanceSampler::State {
  LevelSet level_set;
  openvdb::FloatGrid::ConstPtr grid;
};

DistanceSampler::DistanceSampler(LevelSet level_set) : state_(std::make_unique<State>()) {
  state_->grid = grid_of(level_set);
  state_->level_set = std::move(level_set);
}
DistanceSampler::~DistanceSampler() = default;
DistanceSampler::DistanceSampler(DistanceSampler&&) noexcept = default;

double DistanceSampler::distance(const Vec3d& p) const {
  // An accessor that does not register with the tree: cheap, and safe to make on any thread.
  openvdb::tree::ValueAccessor<const openvdb::FloatTree, false> accessor(state_->grid->tree());
  const openvdb::Vec3d index = state_->grid->worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  return openvdb::tools::BoxSampler::sample(accessor, index);
}

Vec3d DistanceSampler::gradient(const Vec3d& p) const {
  const double h = voxel_size();
  return Vec3d(distance(p + Vec3d(h, 0, 0)) - distance(p - Vec3d(h, 0, 0)),
               distance(p + Vec3d(0, h, 0)) - distance(p - Vec3d(0, h, 0)),
               distance(p + Vec3d(0, 0, h)) - distance(p - Vec3d(0, 0, h))) /
         (2 * h);
}

double DistanceSampler::voxel_size() const { return state_->grid->voxelSize()[0]; }

}  // namespace scatree::volume
