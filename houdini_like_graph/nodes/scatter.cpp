// scatter: attraction points inside a level set or in a shell under its surface.
#include "core/text.h"
#include "houdini_like_graph/nodes/point_params.h"

namespace scatree::graph {
namespace {

NodeSpec declare_scatter() {
  NodeSpec spec("scatter",
                "Fills a level set with attraction points: uniformly inside it (`volume`) or in a shell of `thickness` "
                "under its surface (`surface`); exactly `count` points, or `density` per unit cubed. Each point "
                "carries this cloud's influence radius, kill distance, weight and leaf chance.");
  spec.input("volume", {DataKind::kLevelSet}, "where the points go")
      .outputs(DataKind::kPoints)
      .uses(kUsesName)
      .param(param::choice("mode", "volume", {"volume", "surface"}, "inside the shape, or in a shell under its surface"))
      .param(param::integer("count", 5000, "exact number of points; 0 to use `density`").at_least(0).at_most(1e9))
      .param(param::number("density", 0.0, "points per unit cubed, used when `count` is 0").at_least(0).at_most(1e9)
                 .in("points per world unit cubed"))
      .param(param::number("thickness", 0.1, "surface mode: depth of the shell under the surface").above(0).at_most(1e3)
                 .in("world units"))
      .param(param::number("min_spacing", 0.0, "no two points closer than this (dart throwing); 0 for none")
                 .at_least(0).at_most(1e3).in("world units"))
      .param(param::integer("seed", 1, "random seed; the same seed gives the same points").at_least(0).at_most(2147483647));
  cloud_params(spec, "");
  spec.check_params = [](const nlohmann::json& p) {
    if (p["count"].get<long long>() == 0 && p["density"].get<double>() == 0.0) {
      throw ParamProblem("count", "expected a count above 0, or a density above 0, got neither");
    }
  };
  spec.cooks([](CookContext& c) -> DataPtr {
    sampling::ScatterSettings settings;
    settings.mode = c.text("mode") == "surface" ? sampling::ScatterMode::kSurface : sampling::ScatterMode::kVolume;
    settings.count = static_cast<std::uint64_t>(c.integer("count"));
    settings.density = c.number("density");
    settings.thickness = c.number("thickness");
    settings.min_spacing = c.number("min_spacing");
    settings.max_points = c.limits().max_points;
    settings.cloud = cloud_settings(c);
    const std::uint64_t seed = c.random("points").next_u64();
    return std::make_shared<PointsData>(sampling::scatter(c.input_as<LevelSetData>(0).level_set(), settings, seed));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_scatter)
