// pipe_radii: branch radii from the pipe model.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

NodeSpec declare_pipe_radii() {
  return NodeSpec("pipe_radii",
                  "Gives every node a radius by the pipe model: tips get tip_radius, and a parent's radius r satisfies "
                  "r^e = sum of its children's r^e; optionally tapered along each run, scaled per tree to a root radius, clamped, "
                  "and flared at each tree's base with buttress roots.")
      .input("skeleton", {DataKind::kSkeleton}, "the skeleton to thicken")
      .outputs(DataKind::kSkeleton)
      .param(param::number("tip_radius", 0.004, "radius at every tip").above(0).at_most(1e3).in("world units"))
      .param(param::number("exponent", 2.4, "e; 2 keeps cross-section area, larger values thin the trunk")
                 .at_least(1.5).at_most(3.5))
      .param(param::number("root_radius", 0.0, "scale each tree so its root has this radius; 0 for off").at_least(0).at_most(1e3)
                 .in("world units"))
      .param(param::number("min_radius", 0.0, "no radius below this").at_least(0).at_most(1e3).in("world units"))
      .param(param::number("max_radius", 0.0, "no radius above this; 0 for no limit").at_least(0).at_most(1e3).in("world units"))
      .param(param::number("taper", 0.0, "taper within runs: a run is up to 1 + taper times thicker where it leaves its fork than at "
                                          "its next fork or tip (never thicker than the fork), linear along it; 0 for the pipe "
                                          "model's constant radius")
                 .at_least(0).at_most(10))
      .param(param::number("flare", 0.0, "root flare: buttress roots at each tree's base reach this many root radii beyond the "
                                          "trunk, down to the root's height; they are skeleton nodes that the level set's fillet "
                                          "blends into the trunk; 0 for none")
                 .at_least(0).at_most(20))
      .param(param::number("flare_height", 3.0, "how high up the trunk the buttresses start, in root radii").above(0).at_most(100))
      .param(param::integer("flare_lobes", 5, "buttress roots per tree").at_least(1).at_most(16))
      .cooks([](CookContext& c) -> DataPtr {
        skeleton::PipeSettings s;
        s.tip_radius = c.number("tip_radius");
        s.exponent = c.number("exponent");
        s.root_radius = c.number("root_radius");
        s.min_radius = c.number("min_radius");
        s.max_radius = c.number("max_radius");
        s.taper = c.number("taper");
        s.flare = c.number("flare");
        s.flare_height = c.number("flare_height");
        s.flare_lobes = static_cast<int>(c.integer("flare_lobes"));
        return std::make_shared<SkeletonData>(skeleton::pipe_radii(c.input_as<SkeletonData>(0).skeleton(), s));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_pipe_radii)
