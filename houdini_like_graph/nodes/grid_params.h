// Parameters shared by the nodes that make level sets: voxel size and band half width.
#pragma once

#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "volume/level_set.h"

namespace scatree::graph {

inline NodeSpec& grid_params(NodeSpec& spec, double default_voxel_size) {
  return spec
      .param(param::number("voxel_size", default_voxel_size, "edge of one voxel").above(0).at_most(1e3).in("world units"))
      .param(param::integer("half_width", 3, "narrow-band half width: how far the distance field reaches from the surface")
                 .at_least(1).at_most(32).in("voxels"));
}

inline volume::GridSpec grid_spec(const CookContext& c) {
  volume::GridSpec spec;
  spec.voxel_size = c.number("voxel_size");
  spec.half_width = static_cast<int>(c.integer("half_width"));
  spec.max_voxels = c.limits().max_voxels;
  return spec;
}

inline DataPtr level_set_data(volume::LevelSet level_set, nlohmann::json details = nlohmann::json::object()) {
  return std::make_shared<LevelSetData>(std::move(level_set), std::move(details));
}

}  // namespace scatree::graph
