// skeleton_prune: drops short twigs.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

NodeSpec declare_skeleton_prune() {
  return NodeSpec("skeleton_prune",
                  "Removes twigs (tip back to the nearest branching node) shorter than `min_length`, with their leaf spots.")
      .input("skeleton", {DataKind::kSkeleton}, "the skeleton to prune")
      .outputs(DataKind::kSkeleton)
      .param(param::number("min_length", 0.1, "twigs shorter than this go").at_least(0).at_most(1e6).in("world units"))
      .param(param::integer("passes", 1, "repeat, since pruning makes new twigs").at_least(1).at_most(100))
      .cooks([](CookContext& c) -> DataPtr {
        return std::make_shared<SkeletonData>(skeleton::prune(c.input_as<SkeletonData>(0).skeleton(), c.number("min_length"),
                                                              static_cast<int>(c.integer("passes"))));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_skeleton_prune)
