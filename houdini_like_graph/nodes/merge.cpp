// merge: the union of several inputs of one kind.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

NodeSpec declare_merge() {
  return NodeSpec("merge", "Combines its inputs, in order, into one result of the same kind.")
      .variadic_input("inputs", {DataKind::kMesh, DataKind::kPoints}, "meshes, or point clouds (keeping every point's attributes)")
      .outputs_like_input(0)
      .cooks([](CookContext& c) -> DataPtr {
        if (c.input(0)->kind() == DataKind::kPoints) {
          std::uint64_t total = 0;
          for (std::size_t i = 0; i < c.input_count(); ++i) total += c.input_as<PointsData>(i).points().size();
          if (total > c.limits().max_points) {
            c.fail("the merged cloud would hold " + std::to_string(total) + " points, over the budget of " +
                   std::to_string(c.limits().max_points) + " (--max-points)");
          }
          io::PointCloud points;
          for (std::size_t i = 0; i < c.input_count(); ++i) points.append(c.input_as<PointsData>(i).points());
          return std::make_shared<PointsData>(std::move(points));
        }
        std::vector<const io::Mesh*> meshes;
        for (std::size_t i = 0; i < c.input_count(); ++i) meshes.push_back(&c.input_as<MeshData>(i).mesh());
        return std::make_shared<MeshData>(io::merge_meshes(meshes));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_merge)
