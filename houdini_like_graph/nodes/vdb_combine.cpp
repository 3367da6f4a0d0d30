// vdb_combine: union, intersection or difference of level sets.
#include "houdini_like_graph/nodes/grid_params.h"
#include "volume/operations.h"

namespace scatree::graph {
namespace {

NodeSpec declare_vdb_combine() {
  NodeSpec spec("vdb_combine",
                "Combines level sets left to right: union, intersect, or subtract (the first minus the others). "
                "Inputs of other voxel sizes are resampled to the first.");
  spec.variadic_input("inputs", {DataKind::kLevelSet}, "level sets, in order")
      .outputs(DataKind::kLevelSet)
      .param(param::choice("operation", "union", {"union", "intersect", "subtract"}, "how to combine"))
      .cooks([](CookContext& c) -> DataPtr {
        std::vector<volume::LevelSet> inputs;
        for (std::size_t i = 0; i < c.input_count(); ++i) inputs.push_back(c.input_as<LevelSetData>(i).level_set());
        const std::string op = c.text("operation");
        const auto operation = op == "union"       ? volume::CsgOperation::kUnion
                               : op == "intersect" ? volume::CsgOperation::kIntersect
                                                   : volume::CsgOperation::kSubtract;
        return level_set_data(volume::combine(inputs, operation));
      });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_vdb_combine)
