// sphere: a level-set ball.
#include "houdini_like_graph/nodes/grid_params.h"
#include "volume/primitives.h"

namespace scatree::graph {
namespace {

NodeSpec declare_sphere() {
  NodeSpec spec("sphere", "A solid ball as a level set: the seed thesis's sphere cloud.");
  spec.outputs(DataKind::kLevelSet)
      .param(param::vec3("center", {0, 0, 0}, "centre").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::number("radius", 1.0, "radius").above(0).at_most(1e6).in("world units"));
  grid_params(spec, 0.05).cooks([](CookContext& c) -> DataPtr {
    return level_set_data(volume::make_sphere(c.vec3("center"), c.number("radius"), grid_spec(c)));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_sphere)
