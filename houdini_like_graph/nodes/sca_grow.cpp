// sca_grow: the space colonization growth engine (docs/growth.md).
#include <algorithm>
#include <limits>
#include <map>

#include "core/log.h"
#include "core/text.h"
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "sca/growth.h"
#include "sca/rules.h"
#include "volume/distance_sampler.h"

namespace scatree::graph {
namespace {

// An obstacle level set as the growth engine sees it.
class LevelSetObstacle : public sca::ObstacleField {
 public:
  explicit LevelSetObstacle(const volume::LevelSet& level_set) : sampler_(level_set) {}
  double distance(const Vec3d& p) const override { return sampler_.distance(p); }
  Vec3d gradient(const Vec3d& p) const override { return sampler_.gradient(p); }
  double step() const override { return sampler_.voxel_size() / 2; }

 private:
  volume::DistanceSampler sampler_;
};

// The influence radius and kill distance each input cloud grows with: a point's own where it
// carries one (a value the cloud's node or its file set), else the node's.
nlohmann::json effective_cloud_settings(const io::PointCloud& points, const sca::GrowthSettings& s) {
  struct Range {
    double low = std::numeric_limits<double>::infinity(), high = -std::numeric_limits<double>::infinity();
    void add(double v) { low = std::min(low, v), high = std::max(high, v); }
    nlohmann::json json() const { return low == high ? nlohmann::json(low) : nlohmann::json::array({low, high}); }
    nlohmann::json integers() const {
      const auto a = static_cast<long long>(low), b = static_cast<long long>(high);
      return a == b ? nlohmann::json(a) : nlohmann::json::array({a, b});
    }
  };
  struct Cloud {
    std::size_t points = 0, own_influence = 0, own_kill = 0;
    Range influence, kill, target_tree, order_min, order_max;
  };
  std::map<std::int32_t, Cloud> clouds;
  for (std::size_t i = 0; i < points.size(); ++i) {
    Cloud& cloud = clouds[points.cloud[i]];
    ++cloud.points;
    cloud.own_influence += points.influence_radius[i] > 0;
    cloud.own_kill += points.kill_distance[i] > 0;
    cloud.influence.add(sca::rules::influence_of(points, i, s));
    cloud.kill.add(sca::rules::kill_of(points, i, s));
    cloud.target_tree.add(points.target_tree[i]);
    cloud.order_min.add(points.target_order_min[i]);
    cloud.order_max.add(points.target_order_max[i]);
  }
  auto source = [](std::size_t own, std::size_t all) { return own == 0 ? "sca_grow" : own == all ? "points" : "mixed"; };
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [id, cloud] : clouds) {
    nlohmann::json entry = {{"cloud", id},
                            {"points", cloud.points},
                            {"influence_radius", cloud.influence.json()},
                            {"influence_radius_from", source(cloud.own_influence, cloud.points)},
                            {"kill_distance", cloud.kill.json()},
                            {"kill_distance_from", source(cloud.own_kill, cloud.points)}};
    // Targets only where the cloud has some, so the report of a cloud without them is as it was.
    if (cloud.target_tree.high != io::kAnyTree) entry["target_tree"] = cloud.target_tree.integers();
    if (cloud.order_min.high > 0 || cloud.order_max.low != io::kAnyOrder) {
      entry["target_order_min"] = cloud.order_min.integers();
      entry["target_order_max"] = cloud.order_max.integers();
    }
    out.push_back(entry);
  }
  return out;
}

// The root for root_from: the attraction points' centroid dropped straight down (-Y) onto the
// highest triangle of `ground` below it (a vertical ray against every triangle, in doubles).
Vec3d drop_onto(const io::Mesh& ground, const io::PointCloud& points, const CookContext& c) {
  if (points.size() == 0) c.fail("root_from: there are no attraction points to drop a root from");
  Vec3d centroid(0.0);
  for (const Vec3f& p : points.positions) centroid += Vec3d(p);
  centroid = centroid / static_cast<double>(points.size());
  double best = -std::numeric_limits<double>::infinity();
  for (const io::Triangle& t : ground.triangles) {
    const Vec3d a(ground.positions[t[0]]), b(ground.positions[t[1]]), d(ground.positions[t[2]]);
    // Barycentric coordinates of (x, z) in the triangle's projection onto the XZ plane.
    const double det = (b.x - a.x) * (d.z - a.z) - (d.x - a.x) * (b.z - a.z);
    if (det == 0) continue;
    const double u = ((centroid.x - a.x) * (d.z - a.z) - (d.x - a.x) * (centroid.z - a.z)) / det;
    const double v = ((b.x - a.x) * (centroid.z - a.z) - (centroid.x - a.x) * (b.z - a.z)) / det;
    if (u < 0 || v < 0 || u + v > 1) continue;
    const double y = a.y + u * (b.y - a.y) + v * (d.y - a.y);
    if (y <= centroid.y && y > best) best = y;
  }
  if (!(best > -std::numeric_limits<double>::infinity())) {
    c.fail("root_from: no part of the ground lies below the attraction points' centroid (" + format_number(centroid.x) + ", " +
           format_number(centroid.y) + ", " + format_number(centroid.z) + ")");
  }
  return Vec3d(centroid.x, best, centroid.z);
}

void check_range(const nlohmann::json& p, const char* name) {
  if (p[name][0].get<double>() > p[name][1].get<double>()) {
    throw ParamProblem(name, "expected [min, max] with min <= max, got [" + format_number(p[name][0].get<double>()) +
                                 ", " + format_number(p[name][1].get<double>()) + "]");
  }
}

NodeSpec declare_sca_grow() {
  NodeSpec spec("sca_grow",
                "Grows a branch skeleton into attraction points by space colonization (Runions et al. 2007) with the "
                "seed thesis's extensions: trunk, wobble, dynamic segment length and bias, per-point settings, "
                "obstacles, several competing roots, self-generating clouds, leaf spots, branching angles, a "
                "limit on branch order, clouds that target some trees or orders, layering (branches that reach "
                "the ground root there as new trees) and suckers (shoots from the ground round the roots). "
                "Rules: docs/growth.md.");
  spec.input("attractors", {DataKind::kPoints}, "attraction points, with their per-point settings")
      .optional_input("roots", {DataKind::kPoints}, "one tree grows from each point; default: the `root` parameter")
      .optional_input("obstacles", {DataKind::kLevelSet}, "a level set the tree never enters")
      .optional_input("root_from", {DataKind::kMesh},
                      "a ground mesh: the root is dropped from the attraction points' centroid straight down (-Y) onto "
                      "it (the highest surface below the centroid), instead of the `root` parameter; a level set "
                      "ground goes through convert_vdb first. For a forest, scatter roots on the ground instead")
      .outputs(DataKind::kSkeleton)
      .uses(kUsesName)
      .param(param::vec3("root", {0, 0, 0}, "where the tree starts when no roots are connected").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::number("segment_length", 0.05, "D, the length of every new segment").above(0).at_most(100).in("world units"))
      .param(param::vec2("segment_length_range", {0, 0}, "dynamic segment length: a new D in [min, max] every iteration; [0, 0] for off")
                 .at_least(0).at_most(100).in("world units"))
      .param(param::number("influence_radius", 0.4, "d_i for points that carry none of their own (a cloud's or a file's 0); the report gives each cloud's").above(0).at_most(1e6).in("world units"))
      .param(param::number("kill_distance", 0.06, "d_k for points that carry none of their own (a cloud's or a file's 0); the report gives each cloud's").above(0).at_most(1e6).in("world units"))
      .param(param::vec3("bias", {0, 0, 0}, "g, the tropism added to every growth direction (unit directions have length 1)")
                 .at_least(-100).at_most(100))
      .param(param::integer("dynamic_bias_interval", 0, "a new random bias component every k iterations; 0 for off").at_least(0).at_most(1000000)
                 .in("iterations"))
      .param(param::number("dynamic_bias_magnitude", 0.0, "length of the random bias component").at_least(0).at_most(100))
      .param(param::flag("trunk", true, "trunk nodes reach every point until trunk_reach_kills points have died, so a trunk grows to a distant crown"))
      .param(param::integer("trunk_reach_kills", 5, "points that must die before trunk nodes become ordinary").at_least(0).at_most(1000000000))
      .param(param::number("trunk_wobble", 0.0, "length of a random vector added to each trunk growth direction").at_least(0).at_most(10))
      .param(param::integer("max_iterations", 1000, "stop after this many iterations").at_least(1).at_most(10000000))
      .param(param::integer("max_nodes", 2000000, "stop adding nodes at this count").at_least(1).at_most(1000000000))
      .param(param::integer("max_children", 0, "children a node may have; 0 for no limit").at_least(0).at_most(1000))
      .param(param::vec2("branch_angle_range", {0, 180},
                         "the angle between a new branch (a node's second or later child) and its parent segment; a "
                         "direction outside is bent onto the nearer bound; [0, 180] for off")
                 .at_least(0).at_most(180).in("degrees"))
      .param(param::integer("max_order", 0, "no node of a higher branch order (forks from the root at which it left "
                                            "the main axis; skeleton attribute `order`); 0 for no limit")
                 .at_least(0).at_most(1000000))
      .param(param::flag("layering", false,
                         "a branch that comes down to the ground (layering_ground_y) roots there: its tip stops, and a "
                         "new tree (the next tree id) grows from the ground at that spot, as willows and brambles do"))
      .param(param::number("layering_ground_y", 0.0, "the ground's height for layering").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::integer("layering_min_depth", 10, "a branch roots only this many segments or more from its tree's root")
                 .at_least(1).at_most(1000000).in("segments"))
      .param(param::integer("sucker_start", 0, "the iteration in which each root first grows suckers, shoots from the "
                                               "ground round it that compete with the tree; 0 for off")
                 .at_least(0).at_most(10000000).in("iterations"))
      .param(param::integer("sucker_interval", 0, "more suckers every this many iterations after sucker_start; 0 for once")
                 .at_least(0).at_most(10000000).in("iterations"))
      .param(param::integer("sucker_count", 1, "suckers each root grows each time").at_least(1).at_most(1000))
      .param(param::number("sucker_radius", 0.3, "suckers start within this distance of their root, in its horizontal plane").above(0).at_most(1e6)
                 .in("world units"))
      .param(param::flag("self_generate", false, "when growth stalls, spawn a new cloud ahead of a tip (up to max_clouds)"))
      .param(param::integer("max_clouds", 4, "self-generated clouds at most").at_least(0).at_most(10000))
      .param(param::choice("shape", "sphere", {"sphere", "box"}, "shape of self-generated clouds"))
      .param(param::vec2("cloud_size_range", {0.6, 1.2}, "diameter (sphere) or edge (box) of a self-generated cloud")
                 .above(0).at_most(1e6).in("world units"))
      .param(param::int2("cloud_points_range", {300, 800}, "points in a self-generated cloud").at_least(1).at_most(10000000))
      .param(param::flag("inherit", true, "self-generated clouds take the first attraction point's settings; else drawn around the defaults"))
      .param(param::integer("leaves_per_spawn", 1, "leaf spots made when a point with a leaf chance dies (and its draw succeeds)")
                 .at_least(0).at_most(100))
      .param(param::vec2("leaf_scale_range", {0.8, 1.2}, "scale of each leaf spot, drawn uniformly").above(0).at_most(1000))
      .param(param::integer("leaf_types", 1, "leaf spots get a type id in [0, leaf_types)").at_least(1).at_most(64))
      .param(param::integer("seed", 1, "random seed (with the node name)").at_least(0).at_most(2147483647));
  spec.check_params = [](const nlohmann::json& p) {
    check_range(p, "segment_length_range");
    check_range(p, "cloud_size_range");
    check_range(p, "cloud_points_range");
    check_range(p, "leaf_scale_range");
    check_range(p, "branch_angle_range");
    if (p["segment_length_range"][1].get<double>() > 0 && !(p["segment_length_range"][0].get<double>() > 0)) {
      throw ParamProblem("segment_length_range", "expected a minimum above 0 when the range is on");
    }
    const auto sucker_start = p["sucker_start"].get<long long>();
    if (sucker_start > p["max_iterations"].get<long long>()) {
      throw ParamProblem("sucker_start", "iteration " + std::to_string(sucker_start) + " comes after max_iterations (" +
                                             std::to_string(p["max_iterations"].get<long long>()) + "), so no sucker would grow");
    }
  };
  spec.cooks([](CookContext& c) -> DataPtr {
    sca::GrowthSettings s;
    s.segment_length = c.number("segment_length");
    const auto range = c.vec2("segment_length_range");
    s.dynamic_segment = range[1] > 0;
    s.segment_min = range[0];
    s.segment_max = range[1];
    s.influence_radius = c.number("influence_radius");
    s.kill_distance = c.number("kill_distance");
    s.bias = c.vec3("bias");
    s.dynamic_bias_interval = static_cast<int>(c.integer("dynamic_bias_interval"));
    s.dynamic_bias_magnitude = c.number("dynamic_bias_magnitude");
    s.trunk = c.flag("trunk");
    s.trunk_reach_kills = static_cast<int>(c.integer("trunk_reach_kills"));
    s.trunk_wobble = c.number("trunk_wobble");
    s.max_iterations = static_cast<int>(c.integer("max_iterations"));
    // The node budget (--max-nodes) caps what max_nodes may ask; growth that reaches the budget
    // before its own limit fails below rather than return a tree cut short without saying so.
    const std::int64_t budget = static_cast<std::int64_t>(std::min<std::uint64_t>(c.limits().max_nodes, 1ULL << 62));
    s.max_nodes = std::min<std::int64_t>(c.integer("max_nodes"), budget);
    s.max_points = c.limits().max_points;
    s.max_children = static_cast<int>(c.integer("max_children"));
    const auto angles = c.vec2("branch_angle_range");
    s.branch_angle_min = angles[0];
    s.branch_angle_max = angles[1];
    s.max_order = static_cast<int>(c.integer("max_order"));
    s.layering = c.flag("layering");
    s.layering_ground_y = c.number("layering_ground_y");
    s.layering_min_depth = static_cast<int>(c.integer("layering_min_depth"));
    s.sucker_start = static_cast<int>(c.integer("sucker_start"));
    s.sucker_interval = static_cast<int>(c.integer("sucker_interval"));
    s.sucker_count = static_cast<int>(c.integer("sucker_count"));
    s.sucker_radius = c.number("sucker_radius");
    s.clouds.enabled = c.flag("self_generate");
    s.clouds.max_clouds = static_cast<int>(c.integer("max_clouds"));
    s.clouds.shape = c.text("shape") == "box" ? sca::CloudShape::kBox : sca::CloudShape::kSphere;
    const auto size = c.vec2("cloud_size_range");
    s.clouds.size_min = size[0];
    s.clouds.size_max = size[1];
    const auto count = c.vec2("cloud_points_range");
    s.clouds.points_min = static_cast<int>(count[0]);
    s.clouds.points_max = static_cast<int>(count[1]);
    s.clouds.inherit = c.flag("inherit");
    s.leaves.per_spawn = static_cast<int>(c.integer("leaves_per_spawn"));
    const auto scale = c.vec2("leaf_scale_range");
    s.leaves.scale_min = scale[0];
    s.leaves.scale_max = scale[1];
    s.leaves.types = static_cast<int>(c.integer("leaf_types"));
    s.seed = c.random("growth").next_u64();

    sca::GrowthInput input;
    input.points = &c.input_as<PointsData>(0).points();
    std::unique_ptr<LevelSetObstacle> obstacle;
    const io::Mesh* ground = nullptr;
    for (std::size_t i = 1; i < c.input_count(); ++i) {
      if (c.input(i)->kind() == DataKind::kPoints) {
        for (const Vec3f& p : c.input_as<PointsData>(i).points().positions) input.roots.emplace_back(p);
        if (input.roots.empty()) c.fail("the roots input has no points");
      } else if (c.input(i)->kind() == DataKind::kMesh) {
        ground = &c.input_as<MeshData>(i).mesh();
      } else {
        obstacle = std::make_unique<LevelSetObstacle>(c.input_as<LevelSetData>(i).level_set());
        input.obstacle = obstacle.get();
      }
    }
    if (ground && !input.roots.empty()) c.fail("both roots and root_from are connected; connect one of them");
    if (ground) input.roots.push_back(drop_onto(*ground, *input.points, c));
    if (input.roots.empty()) input.roots.push_back(c.vec3("root"));
    // With layering, trees past the roots' may grow, and a cloud may be meant for one of them.
    for (std::size_t i = 0; i < input.points->size() && !s.layering; ++i) {
      const std::int32_t target = input.points->target_tree[i];
      if (target >= static_cast<std::int32_t>(input.roots.size())) {
        log_warning("node '" + c.node() + "': cloud " + std::to_string(input.points->cloud[i]) + " targets tree " +
                    std::to_string(target) + ", but there are only trees 0 to " + std::to_string(input.roots.size() - 1) +
                    " (one per root), so its points attract nothing");
        break;
      }
    }

    const std::size_t total = input.points->size();
    Progress progress("sca_grow " + c.node(), total);
    sca::GrowthReport report;
    skeleton::Skeleton tree = sca::grow(input, s, &report, [&](int iteration, std::size_t live, std::size_t nodes) {
      progress.update(total > live ? total - live : 0, "iteration " + std::to_string(iteration) + ", " +
                                                           std::to_string(live) + " live points, " + std::to_string(nodes) + " nodes");
    });
    progress.finish();
    if (s.max_nodes == budget && c.integer("max_nodes") > budget && static_cast<std::int64_t>(tree.size()) >= budget) {
      c.fail("the tree reached the node budget of " + std::to_string(budget) + " (--max-nodes) before its own limit of " +
                 std::to_string(c.integer("max_nodes")) + "; raise --max-nodes, or lower max_nodes or the point count",
             "max_nodes");
    }
    if (report.out_of_reach) {
      log_warning("node '" + c.node() + "': no attraction point is within reach of a root, so nothing grew; "
                  "turn on trunk, move the root, or raise influence_radius");
    }
    nlohmann::json details = {{"stop", report.stop_reason}, {"points", report.points}, {"killed", report.killed},
                              {"clouds_spawned", report.clouds_spawned},
                              {"clouds", effective_cloud_settings(*input.points, s)}};
    // Only where the rules are on, so that other reports are as they were.
    if (s.layering) details["layered"] = report.layered;
    if (s.sucker_start > 0) details["suckers"] = report.suckers;
    return std::make_shared<SkeletonData>(std::move(tree), details);
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_sca_grow)
