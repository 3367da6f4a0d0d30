// rop_geometry: writes a mesh to OBJ, PLY (binary), STL (binary) or OFF, by extension.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "io/mesh_files.h"
#include "io/point_files.h"

namespace scatree::graph {
namespace {

NodeSpec declare_rop_geometry() {
  return NodeSpec("rop_geometry", "Writes its mesh to a file; the format follows the extension: .obj and .ply (with normals), .stl "
                  "(binary, face normals), .off, or .usda (USD's text form, with normals). Points go to binary PLY, a "
                  "vertex element with x y z and every per-point attribute.")
      .input("input", {DataKind::kMesh, DataKind::kPoints}, "the mesh, or points (PLY only, with their attributes)")
      .outputs(DataKind::kNone)
      .param(param::output_file("path", "$OUT/$OS.obj", "file to write, usually with $F4 for sequences; relative to $HIP")
                 .with_extensions(io::writable_mesh_extensions()))
      .cooks([](CookContext& c) -> DataPtr {
        const auto path = c.path("path");
        if (c.input(0)->kind() == DataKind::kPoints) {
          if (path.extension() != ".ply") c.fail("points are written as .ply, with their attributes", "path");
          io::write_point_ply(c.input_as<PointsData>(0).points(), path);
          c.wrote(path);
          return nullptr;
        }
        io::write_mesh_file(c.input_as<MeshData>(0).mesh(), path);
        c.wrote(path);
        return nullptr;
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_rop_geometry)
