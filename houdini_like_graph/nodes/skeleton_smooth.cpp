// skeleton_smooth: removes the zig-zag of growth.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

NodeSpec declare_skeleton_smooth() {
  return NodeSpec("skeleton_smooth",
                  "Smooths a skeleton's zig-zag: every node but roots and tips moves `strength` of the way to the mean "
                  "of its parent and children, `iterations` times.")
      .input("skeleton", {DataKind::kSkeleton}, "the skeleton to smooth")
      .outputs(DataKind::kSkeleton)
      .param(param::integer("iterations", 3, "smoothing passes").at_least(0).at_most(1000))
      .param(param::number("strength", 0.5, "how far a node moves towards its neighbours' mean each pass").at_least(0).at_most(1))
      .cooks([](CookContext& c) -> DataPtr {
        return std::make_shared<SkeletonData>(skeleton::smooth(c.input_as<SkeletonData>(0).skeleton(),
                                                               static_cast<int>(c.integer("iterations")), c.number("strength")));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_skeleton_smooth)
