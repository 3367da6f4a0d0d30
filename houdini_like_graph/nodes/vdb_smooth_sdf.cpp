// vdb_smooth_sdf: smoothing filters on a level set.
#include "houdini_like_graph/nodes/grid_params.h"
#include "volume/operations.h"

namespace scatree::graph {
namespace {

NodeSpec declare_vdb_smooth_sdf() {
  NodeSpec spec("vdb_smooth_sdf", "Smooths a level set's surface with OpenVDB's level-set filters.");
  spec.input("input", {DataKind::kLevelSet}, "the level set to smooth")
      .outputs(DataKind::kLevelSet)
      .param(param::choice("filter", "mean", {"mean", "gaussian", "median", "mean_curvature"},
                           "the filter; mean curvature flow ignores `width`"))
      .param(param::integer("width", 1, "filter radius").at_least(1).at_most(8).in("voxels"))
      .param(param::integer("iterations", 1, "how many times to apply the filter").at_least(1).at_most(100))
      .cooks([](CookContext& c) -> DataPtr {
        const std::string f = c.text("filter");
        const auto filter = f == "mean"       ? volume::SmoothFilter::kMean
                            : f == "gaussian" ? volume::SmoothFilter::kGaussian
                            : f == "median"   ? volume::SmoothFilter::kMedian
                                              : volume::SmoothFilter::kMeanCurvature;
        return level_set_data(volume::smooth(c.input_as<LevelSetData>(0).level_set(), filter,
                                             static_cast<int>(c.integer("width")), static_cast<int>(c.integer("iterations"))));
      });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_vdb_smooth_sdf)
