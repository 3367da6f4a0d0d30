// Internal to src/volume and src/sampling: the OpenVDB grid behind a LevelSet.
#pragma once

#include <openvdb/openvdb.h>

#include "core/interrupt.h"
#include "volume/level_set.h"

namespace scatree::volume {

struct LevelSet::Grid {
  openvdb::FloatGrid::Ptr grid;
};

// An OpenVDB interrupter that lets long operations stop on Ctrl-C.
struct InterruptCheck {
  void start(const char* = nullptr) {}
  void end() {}
  bool wasInterrupted(int = -1) { return interrupted(); }
};

// openvdb::initialize(), once.
void ensure_openvdb();

inline LevelSet wrap(openvdb::FloatGrid::Ptr grid) {
  auto holder = std::make_shared<LevelSet::Grid>();
  holder->grid = std::move(grid);
  return LevelSet(std::move(holder));
}

inline openvdb::FloatGrid::ConstPtr grid_of(const LevelSet& level_set) { return level_set.grid().grid; }

}  // namespace scatree::volume
