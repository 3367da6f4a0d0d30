// The plain reference of the growth rules (docs/growth.md): every live point against every node,
// every iteration, with no caching and no spatial structure. It shares only the rule primitives
// of sca/rules.h (random draws, direction finishing, obstacle placement, leaf spots, spawned
// clouds, the branching angle's bend, the suckers' spots); the search, association, targets,
// branch orders, summation order, growth order, kills, the trunk rule, layering and where suckers
// go are written here again from the document.
#pragma once

#include <cmath>
#include <limits>
#include <optional>

#include "sca/growth.h"
#include "sca/rules.h"

namespace scatree::test {

inline skeleton::Skeleton reference_grow(const sca::GrowthInput& input, const sca::GrowthSettings& s) {
  namespace rules = sca::rules;
  io::PointCloud points = *input.points;
  const io::PointCloud first_cloud = points;
  std::vector<char> alive(points.size(), 1);
  skeleton::Skeleton tree;
  std::vector<std::vector<std::int32_t>> children;
  std::vector<std::int32_t> order;  // branch orders, kept here apart from the skeleton's own
  std::vector<char> rooted;         // tips that rooted by layering: no point sees them
  for (std::size_t r = 0; r < input.roots.size(); ++r) {
    tree.add_node(input.roots[r], -1, s.trunk, static_cast<std::int32_t>(r), 0);
    children.emplace_back();
    order.push_back(0);
    rooted.push_back(0);
  }
  tree.trees = static_cast<std::int32_t>(input.roots.size());
  bool trunk_mode = s.trunk;
  std::size_t killed = 0;

  auto d2_of = [&](std::size_t p, std::size_t v) {
    const Vec3d& q = tree.positions[v];
    const double dx = static_cast<double>(points.positions[p].x) - q.x;
    const double dy = static_cast<double>(points.positions[p].y) - q.y;
    const double dz = static_cast<double>(points.positions[p].z) - q.z;
    return dx * dx + dy * dy + dz * dz;
  };
  // A point sees only the nodes it targets (their tree id and order), and never a rooted tip.
  auto sees = [&](std::size_t p, std::size_t v) {
    const std::int32_t t = points.target_tree[p];
    return !rooted[v] && (t == -1 || t == tree.tree[v]) && order[v] >= points.target_order_min[p] && order[v] <= points.target_order_max[p];
  };
  // Every live point within its kill distance of any node dies; the nearest such node (lowest
  // index on ties) is the one that may grow its leaves.
  auto kill_pass = [&](int iteration, std::size_t from) {
    for (std::size_t p = from; p < points.size(); ++p) {
      if (!alive[p]) continue;
      const double dk = rules::kill_of(points, p, s);
      std::int32_t killer = -1;
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t v = 0; v < tree.size(); ++v) {
        if (!sees(p, v)) continue;
        const double d2 = d2_of(p, v);
        if (d2 < dk * dk && d2 < best) best = d2, killer = static_cast<std::int32_t>(v);
      }
      if (killer < 0) continue;
      alive[p] = 0;
      ++killed;
      rules::spawn_leaves(s, iteration, p, points.leaf_chance[p], killer, tree.positions[static_cast<std::size_t>(killer)],
                          tree.leaves);
    }
    if (trunk_mode && killed > static_cast<std::size_t>(s.trunk_reach_kills)) trunk_mode = false;
  };
  auto live = [&] { return static_cast<std::size_t>(std::count(alive.begin(), alive.end(), 1)); };

  kill_pass(0, 0);
  int iteration = 0, spawned = 0;
  while (live() > 0 && iteration < s.max_iterations && static_cast<std::int64_t>(tree.size()) < s.max_nodes) {
    ++iteration;
    const double D = rules::segment_length(s, iteration);
    const Vec3d g = rules::bias(s, iteration);
    // Association: the nearest node in reach (trunk nodes reach everything while the trunk rule
    // holds), lowest index on ties.
    std::vector<std::int32_t> assoc(points.size(), -1);
    for (std::size_t p = 0; p < points.size(); ++p) {
      if (!alive[p]) continue;
      const double di = rules::influence_of(points, p, s);
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t v = 0; v < tree.size(); ++v) {
        if (!sees(p, v)) continue;
        const double d2 = d2_of(p, v);
        const bool reaches = d2 < di * di || (trunk_mode && tree.trunk[v]);
        if (reaches && d2 < best) best = d2, assoc[p] = static_cast<std::int32_t>(v);
      }
    }
    // Attraction sums in ascending point index.
    const std::size_t n = tree.size();
    std::vector<Vec3d> sum(n, Vec3d(0.0)), first(n, Vec3d(0.0));
    // positive: some point of S(v) with a positive weight sees v's next child, as its first child
    // (of v's order) or as a branch (of the next order).
    std::vector<char> has(n, 0), positive_first(n, 0), positive_branch(n, 0);
    for (std::size_t p = 0; p < points.size(); ++p) {
      if (assoc[p] < 0) continue;
      const std::size_t v = static_cast<std::size_t>(assoc[p]);
      const Vec3d d(static_cast<double>(points.positions[p].x) - tree.positions[v].x,
                    static_cast<double>(points.positions[p].y) - tree.positions[v].y,
                    static_cast<double>(points.positions[p].z) - tree.positions[v].z);
      const Vec3d term = d * (static_cast<double>(points.weight[p]) / d.length());
      if (!has[v]) first[v] = term;
      has[v] = 1;
      sum[v] += term;
      if (points.weight[p] > 0) {
        const std::int32_t t = points.target_tree[p];
        const bool tree_seen = t == -1 || t == tree.tree[v];
        auto order_seen = [&](std::int32_t o) { return o >= points.target_order_min[p] && o <= points.target_order_max[p]; };
        positive_first[v] = positive_first[v] || (tree_seen && order_seen(order[v]));
        positive_branch[v] = positive_branch[v] || (tree_seen && order_seen(order[v] + 1));
      }
    }
    // Growth, in ascending node order; children appended in their parents' order.
    std::vector<std::pair<std::int32_t, Vec3d>> grown;
    for (std::size_t v = 0; v < n; ++v) {
      // The first child keeps the node's order; a later one starts a branch of the next order.
      const bool branches = !children[v].empty();
      if (!has[v] || !(branches ? positive_branch[v] : positive_first[v])) continue;
      if (s.max_children > 0 && children[v].size() >= static_cast<std::size_t>(s.max_children)) continue;
      if (s.max_order > 0 && order[v] + (branches ? 1 : 0) > s.max_order) continue;
      const Vec3d wobble = trunk_mode && tree.trunk[v] ? rules::wobble(s, iteration, static_cast<std::int32_t>(v)) : Vec3d(0.0);
      Vec3d direction = rules::finish_direction(rules::attraction_direction(sum[v], first[v]), g, wobble);
      const std::int32_t up = tree.parent[v];
      const bool limited = s.branch_angle_min > 0 || s.branch_angle_max < 180;
      if (branches && limited && up >= 0) {
        const Vec3d axis = tree.positions[v] - tree.positions[static_cast<std::size_t>(up)];
        if (axis.length() > 1e-12) direction = rules::limit_branch_angle(direction, axis / axis.length(), s);
      }
      std::optional<Vec3d> child = rules::place_child(tree.positions[v], direction, D, input.obstacle);
      if (!child) continue;
      bool coincides = false;
      for (std::int32_t c : children[v]) coincides = coincides || (tree.positions[static_cast<std::size_t>(c)] - *child).length() < rules::kCoincide * D;
      if (!coincides) grown.emplace_back(static_cast<std::int32_t>(v), *child);
    }
    std::size_t added = 0;
    // A new node, with the reference's own bookkeeping: its order, children and rooted flag.
    auto add = [&](const Vec3d& position, std::int32_t up, bool trunk, std::int32_t tree_id) {
      const std::int32_t node = tree.add_node(position, up, trunk, tree_id, iteration);
      order.push_back(up < 0 ? 0 : order[static_cast<std::size_t>(up)] + (children[static_cast<std::size_t>(up)].empty() ? 0 : 1));
      tree.order.back() = order.back();
      children.emplace_back();
      rooted.push_back(0);
      if (up >= 0) children[static_cast<std::size_t>(up)].push_back(node);
      ++added;
      return node;
    };
    for (const auto& [v, position] : grown) {
      const std::size_t vi = static_cast<std::size_t>(v);
      // Layering: a child at or below the ground, from a node above it, far enough from its root.
      const double ground = s.layering_ground_y;
      const bool layers = s.layering && position.y <= ground && tree.positions[vi].y > ground &&
                          tree.depth[vi] + 1 >= s.layering_min_depth;
      if (static_cast<std::int64_t>(tree.size()) + (layers ? 2 : 1) > s.max_nodes) break;
      const std::int32_t child = add(position, v, trunk_mode && tree.trunk[vi], tree.tree[vi]);
      if (layers) {
        rooted[static_cast<std::size_t>(child)] = 1;
        add(Vec3d(position.x, ground, position.z), -1, false, tree.trees++);
      }
    }
    // Suckers: after the children, if any grew, root by root, each spot outside the obstacle.
    if (added > 0 && rules::sucker_iteration(s, iteration)) {
      bool full = false;
      for (std::size_t r = 0; r < input.roots.size() && !full; ++r) {
        for (const Vec3d& spot : rules::sucker_spots(s, iteration, r, tree.positions[r])) {
          if (input.obstacle && !(input.obstacle->distance(spot) > 0.0)) continue;
          if (static_cast<std::int64_t>(tree.size()) >= s.max_nodes) {
            full = true;
            break;
          }
          add(spot, static_cast<std::int32_t>(r), trunk_mode && tree.trunk[r], tree.tree[r]);
        }
      }
    }
    if (added == 0) {
      if (s.clouds.enabled && spawned < s.clouds.max_clouds) {
        const int index = spawned++;
        const std::int32_t tip = rules::choose_tip(tree, index, s.seed);
        const std::int32_t id = *std::max_element(points.cloud.begin(), points.cloud.end()) + 1;
        const std::size_t from = points.size();
        points.append(rules::spawn_cloud(s, index, tree, tip, first_cloud, id));
        alive.resize(points.size(), 1);
        kill_pass(iteration, from);
        continue;
      }
      break;
    }
    kill_pass(iteration, 0);
  }
  tree.iterations = iteration;
  return tree;
}

}  // namespace scatree::test
