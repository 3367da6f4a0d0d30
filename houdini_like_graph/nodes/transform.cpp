// transform: translate, rotate and scale geometry about a pivot.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

DataPtr transformed(const DataPtr& input, const Mat44d& matrix, const CookContext& c) {
  switch (input->kind()) {
    case DataKind::kMesh: {
      io::Mesh mesh = dynamic_cast<const MeshData&>(*input).mesh();
      io::transform_mesh(mesh, matrix);
      return std::make_shared<MeshData>(std::move(mesh));
    }
    default:
      c.fail(std::string("cannot transform ") + data_kind_article(input->kind()) + " yet");
  }
}

NodeSpec declare_transform() {
  return NodeSpec("transform", "Scales, rotates (X, then Y, then Z) and then translates its input about a pivot.")
      .input("input", {DataKind::kMesh}, "geometry to move")
      .outputs_like_input(0)
      .param(param::vec3("translate", {0, 0, 0}, "offset, applied last").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::vec3("rotate", {0, 0, 0}, "rotation about X, then Y, then Z").at_least(-3600).at_most(3600).in("degrees"))
      .param(param::vec3("scale", {1, 1, 1}, "per-axis scale; a negative component mirrors (winding is kept outward)")
                 .at_least(-1e6).at_most(1e6))
      .param(param::number("uniform_scale", 1.0, "scale on every axis, multiplied with `scale`").above(0).at_most(1e6))
      .param(param::vec3("pivot", {0, 0, 0}, "centre of scaling and rotation").at_least(-1e6).at_most(1e6).in("world units"))
      .cooks([](CookContext& c) -> DataPtr {
        const Vec3d scale = c.vec3("scale") * c.number("uniform_scale");
        if (scale.x == 0.0 || scale.y == 0.0 || scale.z == 0.0) c.fail("expected no zero component, it flattens the input", "scale");
        return transformed(c.input(0), compose_transform(c.vec3("translate"), c.vec3("rotate"), scale, c.vec3("pivot")), c);
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_transform)
