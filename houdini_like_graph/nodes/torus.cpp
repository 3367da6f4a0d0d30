// torus: a level-set ring around the Y axis.
#include "houdini_like_graph/nodes/grid_params.h"
#include "core/text.h"
#include "volume/primitives.h"

namespace scatree::graph {
namespace {

NodeSpec declare_torus() {
  NodeSpec spec("torus", "A solid ring around the Y axis as a level set.");
  spec.outputs(DataKind::kLevelSet)
      .param(param::vec3("center", {0, 0, 0}, "centre").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::number("major_radius", 1.0, "centre to the middle of the tube").above(0).at_most(1e6).in("world units"))
      .param(param::number("minor_radius", 0.25, "radius of the tube").above(0).at_most(1e6).in("world units"));
  spec.check_params = [](const nlohmann::json& p) {
    if (p["minor_radius"].get<double>() >= p["major_radius"].get<double>()) {
      throw ParamProblem("minor_radius", "expected a number below major_radius (" +
                                             format_number(p["major_radius"].get<double>()) + "), got " +
                                             format_number(p["minor_radius"].get<double>()) + ": the ring would close up");
    }
  };
  grid_params(spec, 0.05).cooks([](CookContext& c) -> DataPtr {
    return level_set_data(
        volume::make_torus(c.vec3("center"), c.number("major_radius"), c.number("minor_radius"), grid_spec(c)));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_torus)
