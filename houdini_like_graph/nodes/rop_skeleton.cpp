// rop_skeleton: writes a skeleton as PLY (vertices, edges, leaves) or OBJ polylines.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "io/skeleton_files.h"

namespace scatree::graph {
namespace {

NodeSpec declare_rop_skeleton() {
  return NodeSpec("rop_skeleton",
                  "Writes a skeleton: .ply holds a vertex element (x y z radius parent depth order tree; parent -1 at a root, order the branch order), "
                  "an edge element and a leaf element; .obj holds one polyline per unbranched run.")
      .input("skeleton", {DataKind::kSkeleton}, "the skeleton to write")
      .outputs(DataKind::kNone)
      .param(param::output_file("path", "$OUT/$OS.ply", "file to write; relative to $HIP").with_extensions({".ply", ".obj"}))
      .cooks([](CookContext& c) -> DataPtr {
        const auto path = c.path("path");
        io::write_skeleton_file(c.input_as<SkeletonData>(0).skeleton(), path);
        c.wrote(path);
        return nullptr;
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_rop_skeleton)
