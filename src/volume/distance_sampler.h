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
  friend class DistanceProbe;
  struct State;
  std::unique_ptr<State> state_;
};

// A DistanceSampler for one thread at a time, for loops over many nearby points: it keeps
// OpenVDB's accessor (its cached path down the tree) from one point to the next, and reads the
// distance and its gradient from one stencil of 32 voxels instead of seven lookups of eight.
// The values are DistanceSampler's, to rounding.
class DistanceProbe {
 public:
  explicit DistanceProbe(const DistanceSampler& sampler);
  ~DistanceProbe();
  DistanceProbe(const DistanceProbe&) = delete;
  DistanceProbe& operator=(const DistanceProbe&) = delete;

  double distance(const Vec3d& p);
  // The distance at p, and its gradient by central differences one voxel wide.
  double distance_and_gradient(const Vec3d& p, Vec3d& gradient);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace scatree::volume
