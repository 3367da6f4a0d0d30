// file_points: attraction points from a PLY vertex element or XYZ text.
#include "houdini_like_graph/nodes/point_params.h"
#include "io/point_files.h"

namespace scatree::graph {
namespace {

NodeSpec declare_file_points() {
  NodeSpec spec("file_points",
                "Reads attraction points from PLY (a vertex element; the attributes influence_radius, kill_distance, "
                "weight, leaf_chance, cloud, target_tree, target_order_min and target_order_max are kept where present) or from XYZ text. The parameters below fill in "
                "what the file lacks.");
  spec.outputs(DataKind::kPoints)
      .param(param::input_file("path", "", "point file; relative paths are relative to the graph file ($HIP)")
                 .with_extensions({".ply", ".xyz", ".txt"}));
  cloud_params(spec, "default ");
  spec.cooks([](CookContext& c) -> DataPtr {
    io::PointCloud points = io::read_point_file(c.path("path"), cloud_settings(c));
    if (points.size() > c.limits().max_points) c.fail("the file has more points than the budget (--max-points)", "path");
    return std::make_shared<PointsData>(std::move(points));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_file_points)
