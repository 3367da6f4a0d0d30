// vdb_reshape: morphology on a level set, in world units.
#include "houdini_like_graph/nodes/grid_params.h"
#include "volume/operations.h"

namespace scatree::graph {
namespace {

NodeSpec declare_vdb_reshape() {
  NodeSpec spec("vdb_reshape",
                "Moves a level set's surface: dilate grows and erode shrinks by `distance`; offset grows for a "
                "positive and shrinks for a negative distance; open (erode, dilate) removes thin parts, close "
                "(dilate, erode) fills narrow gaps.");
  spec.input("input", {DataKind::kLevelSet}, "the level set to reshape")
      .outputs(DataKind::kLevelSet)
      .param(param::choice("operation", "offset", {"dilate", "erode", "offset", "open", "close"}, "the operation"))
      .param(param::number("distance", 0.1, "how far the surface moves").at_least(-1e3).at_most(1e3).in("world units"))
      .cooks([](CookContext& c) -> DataPtr {
        const std::string op = c.text("operation");
        const auto operation = op == "dilate"  ? volume::ReshapeOperation::kDilate
                               : op == "erode" ? volume::ReshapeOperation::kErode
                               : op == "open"  ? volume::ReshapeOperation::kOpen
                               : op == "close" ? volume::ReshapeOperation::kClose
                                               : volume::ReshapeOperation::kOffset;
        return level_set_data(volume::reshape(c.input_as<LevelSetData>(0).level_set(), operation, c.number("distance"),
                                              c.limits().max_voxels));
      });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_vdb_reshape)
