// box: a level-set box.
#include "houdini_like_graph/nodes/grid_params.h"
#include "volume/primitives.h"

namespace scatree::graph {
namespace {

NodeSpec declare_box() {
  NodeSpec spec("box", "A solid axis-aligned box as a level set: the seed thesis's cube cloud.");
  spec.outputs(DataKind::kLevelSet)
      .param(param::vec3("center", {0, 0, 0}, "centre").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::vec3("size", {1, 1, 1}, "edge lengths along X, Y and Z").above(0).at_most(1e6).in("world units"));
  grid_params(spec, 0.05).cooks([](CookContext& c) -> DataPtr {
    return level_set_data(volume::make_box(c.vec3("center"), c.vec3("size"), grid_spec(c)));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_box)
