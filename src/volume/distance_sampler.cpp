#include "volume/distance_sampler.h"

#include <openvdb/tools/Interpolation.h>

#include <cmath>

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

struct DistanceProbe::State {
  explicit State(const openvdb::FloatGrid& g) : grid(g), accessor(g.tree()) {}
  const openvdb::FloatGrid& grid;
  openvdb::tree::ValueAccessor<const openvdb::FloatTree, false> accessor;
};

DistanceProbe::DistanceProbe(const DistanceSampler& sampler) : state_(std::make_unique<State>(*sampler.state_->grid)) {}
DistanceProbe::~DistanceProbe() = default;

double DistanceProbe::distance(const Vec3d& p) {
  const openvdb::Vec3d index = state_->grid.worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  return openvdb::tools::BoxSampler::sample(state_->accessor, index);
}

double DistanceProbe::distance_and_gradient(const Vec3d& p, Vec3d& gradient) {
  using openvdb::Coord;
  using Leaf = openvdb::FloatTree::LeafNodeType;
  const openvdb::Vec3d index = state_->grid.worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  const Coord base(static_cast<int>(std::floor(index.x())), static_cast<int>(std::floor(index.y())),
                   static_cast<int>(std::floor(index.z())));
  const openvdb::Vec3d uvw = index - base.asVec3d();
  // v[x + 1][y + 1][z + 1] for the voxels base + (x, y, z) with x, y, z in -1..2 that the seven
  // samples (at p and one voxel either way along each axis) read: 32 of the 64.
  float v[4][4][4];
  auto wanted = [](int x, int y, int z) { return (x < 1 || x > 2) + (y < 1 || y > 2) + (z < 1 || z > 2) <= 1; };
  const Leaf* leaf = state_->accessor.probeConstLeaf(base);
  const Coord local = base - (leaf ? leaf->origin() : Coord(0));
  if (leaf && local.x() >= 1 && local.x() <= 5 && local.y() >= 1 && local.y() <= 5 && local.z() >= 1 && local.z() <= 5) {
    const float* data = leaf->buffer().data();
    for (int x = 0; x < 4; ++x) {
      for (int y = 0; y < 4; ++y) {
        for (int z = 0; z < 4; ++z) {
          if (wanted(x, y, z)) v[x][y][z] = data[Leaf::coordToOffset(base + Coord(x - 1, y - 1, z - 1))];
        }
      }
    }
  } else {
    for (int x = 0; x < 4; ++x) {
      for (int y = 0; y < 4; ++y) {
        for (int z = 0; z < 4; ++z) {
          if (wanted(x, y, z)) v[x][y][z] = state_->accessor.getValue(base + Coord(x - 1, y - 1, z - 1));
        }
      }
    }
  }
  auto sample = [&](int dx, int dy, int dz) {
    float data[2][2][2];
    for (int x = 0; x < 2; ++x) {
      for (int y = 0; y < 2; ++y) {
        for (int z = 0; z < 2; ++z) data[x][y][z] = v[x + 1 + dx][y + 1 + dy][z + 1 + dz];
      }
    }
    return static_cast<double>(openvdb::tools::BoxSampler::trilinearInterpolation(data, uvw));
  };
  const double h = state_->grid.voxelSize()[0];
  gradient = Vec3d(sample(1, 0, 0) - sample(-1, 0, 0), sample(0, 1, 0) - sample(0, -1, 0), sample(0, 0, 1) - sample(0, 0, -1)) / (2 * h);
  return sample(0, 0, 0);
}

}  // namespace scatree::volume
