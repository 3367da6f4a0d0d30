// cone: a level-set cone standing on its base.
#include "houdini_like_graph/nodes/grid_params.h"
#include "volume/primitives.h"

namespace scatree::graph {
namespace {

NodeSpec declare_cone() {
  NodeSpec spec("cone", "A solid cone as a level set, base disc at `center`, apex `height` above it along +Y.");
  spec.outputs(DataKind::kLevelSet)
      .param(param::vec3("center", {0, 0, 0}, "centre of the base disc").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::number("radius", 1.0, "base radius").above(0).at_most(1e6).in("world units"))
      .param(param::number("height", 2.0, "base to apex").above(0).at_most(1e6).in("world units"));
  grid_params(spec, 0.05).cooks([](CookContext& c) -> DataPtr {
    return level_set_data(volume::make_cone(c.vec3("center"), c.number("radius"), c.number("height"), grid_spec(c)));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_cone)
