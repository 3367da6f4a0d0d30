// rop_geometry: writes a mesh to OBJ, PLY (binary), STL (binary) or OFF, by extension.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "io/mesh_files.h"

namespace scatree::graph {
namespace {

NodeSpec declare_rop_geometry() {
  return NodeSpec("rop_geometry", "Writes its mesh to a file; the format follows the extension (.obj, .ply, .stl, .off).")
      .input("input", {DataKind::kMesh}, "the mesh to write")
      .outputs(DataKind::kNone)
      .param(param::output_file("path", "$OUT/$OS.obj", "file to write, usually with $F4 for sequences; relative to $HIP")
                 .with_extensions({".obj", ".ply", ".stl", ".off"}))
      .cooks([](CookContext& c) -> DataPtr {
        const auto path = c.path("path");
        io::write_mesh_file(c.input_as<MeshData>(0).mesh(), path);
        c.wrote(path);
        return nullptr;
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_rop_geometry)
