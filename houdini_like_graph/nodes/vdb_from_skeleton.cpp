// vdb_from_skeleton: the tree's tapered round cones as one level set.
#include <algorithm>

#include "houdini_like_graph/nodes/grid_params.h"
#include "tubes/tubes.h"

namespace scatree::graph {
namespace {

NodeSpec declare_vdb_from_skeleton() {
  NodeSpec spec("vdb_from_skeleton",
                "Turns a skeleton with radii into one level set: every segment a tapered round cone (exact signed "
                "distance in the narrow band), consecutive segments sharing their joint sphere so nothing gaps, and "
                "an optional fillet (a smooth minimum between the segments that meet at a fork) that gives branch collars "
                "instead of creases.");
  spec.input("skeleton", {DataKind::kSkeleton}, "a skeleton with radii (pipe_radii)")
      .outputs(DataKind::kLevelSet)
      .revision(2)  // 2: the fillet blends every pair of fork segments near a voxel, not only the nearest two
      .param(param::number("voxel_size", 0.0, "edge of one voxel; 0 for automatic: the thinnest radius / 1.6")
                 .at_least(0).at_most(1e3).in("world units"))
      .param(param::integer("half_width", 3, "narrow-band half width").at_least(1).at_most(32).in("voxels"))
      .param(param::number("fillet", -1.0, "radius of the collar where branches meet; 0 for none, -1 for automatic (the thinnest radius)")
                 .at_least(-1).at_most(1e3).in("world units"))
      .param(param::number("min_twig_voxels", 0.75, "no radius below this many voxels, so that no twig vanishes")
                 .at_least(0.25).at_most(10).in("voxels"));
  spec.cooks([](CookContext& c) -> DataPtr {
    const skeleton::Skeleton& tree = c.input_as<SkeletonData>(0).skeleton();
    tubes::TubeSettings s;
    s.grid.voxel_size = c.number("voxel_size");
    s.grid.half_width = static_cast<int>(c.integer("half_width"));
    s.grid.max_voxels = c.limits().max_voxels;
    s.min_twig_voxels = c.number("min_twig_voxels");
    s.fillet = c.number("fillet");
    if (s.fillet < 0) {
      float thinnest = tree.radius.empty() ? 0.0f : *std::min_element(tree.radius.begin(), tree.radius.end());
      s.fillet = thinnest;
    }
    tubes::TubeReport report;
    volume::LevelSet level_set = tubes::skeleton_to_level_set(tree, s, &report);
    return level_set_data(std::move(level_set), {{"segments", report.segments}, {"clamped_nodes", report.clamped_nodes},
                                                 {"fillet", s.fillet}, {"voxel_bound", report.voxel_bound}});
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_vdb_from_skeleton)
