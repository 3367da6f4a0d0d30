// file_mesh: a mesh from an OBJ, PLY, STL or OFF file, optionally scaled, rotated and moved.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "io/mesh_files.h"

namespace scatree::graph {
namespace {

NodeSpec declare_file_mesh() {
  return NodeSpec("file_mesh", "Loads a triangle or polygon mesh from an OBJ, PLY, STL or OFF file.")
      .outputs(DataKind::kMesh)
      .param(param::input_file("path", "", "mesh file; relative paths are relative to the graph file ($HIP)")
                 .with_extensions({".obj", ".ply", ".stl", ".off"}))
      .param(param::number("scale", 1.0, "uniform scale applied after loading").above(0).at_most(1e6))
      .param(param::vec3("rotate", {0, 0, 0}, "rotation about X, then Y, then Z")
                 .at_least(-3600).at_most(3600).in("degrees"))
      .param(param::vec3("translate", {0, 0, 0}, "offset applied after scale and rotation")
                 .at_least(-1e6).at_most(1e6).in("world units"))
      .cooks([](CookContext& c) -> DataPtr {
        io::Mesh mesh = io::read_mesh_file(c.path("path"));
        const double s = c.number("scale");
        io::transform_mesh(mesh, compose_transform(c.vec3("translate"), c.vec3("rotate"), Vec3d(s, s, s)));
        return std::make_shared<MeshData>(std::move(mesh));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_file_mesh)
