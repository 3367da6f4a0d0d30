// Reads a level set's signed distance and gradient at world positions, from any thread.
#pragma once

#include <memory>

#include "volume/level_set.h"

namespace scatree::volume {

class DistanceSampler {
 public:
  explicit DistanceSampler(LevelSet level_set);
  ~DistanceSampler();
  DistanceSampler(DistanceSampler&&) noexcept;

  double distance(const Vec3d& p) const;  // trilinear; +/- the band's half width beyond it
  Vec3d gradient(const Vec3d& p) const;   // central differences one voxel wide
  double voxel_size() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace scatree::volume
