// The per-cloud settings every attraction point carries, shared by the nodes that make points.
#pragma once

#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "sampling/scatter.h"

namespace scatree::graph {

inline NodeSpec& cloud_params(NodeSpec& spec, const char* what) {
  const std::string prefix = what;
  return spec
      .param(param::number("influence_radius", 0.0, prefix + "influence radius d_i: a point attracts tree nodes this close; "
                                                   "0: none of its own, so sca_grow's influence_radius applies")
                 .at_least(0).at_most(1e6).in("world units"))
      .param(param::number("kill_distance", 0.0, prefix + "kill distance d_k: a node this close removes the point; "
                                                "0: none of its own, so sca_grow's kill_distance applies")
                 .at_least(0).at_most(1e6).in("world units"))
      .param(param::number("weight", 1.0, prefix + "weight w(s) in the growth direction; negative repels").at_least(-100).at_most(100))
      .param(param::number("leaf_chance", 0.0, prefix + "chance that the node killing the point grows leaves").at_least(0).at_most(1))
      .param(param::integer("cloud", 0, prefix + "cloud id, kept through merges").at_least(0).at_most(1000000))
      .param(param::integer("target_tree", io::kAnyTree, prefix + "target tree: the one tree (a root's index) whose nodes the "
                                                         "points attract and are killed by; -1: every tree")
                 .at_least(-1).at_most(1000000))
      .param(param::int2("target_order_range", {0, io::kAnyOrder},
                         prefix + "target orders: the branch orders (docs/growth.md) of the nodes the points attract and are "
                                  "killed by, inclusive; [0, 2147483647]: every order")
                 .at_least(0).at_most(io::kAnyOrder));
}

inline io::PointAttributes cloud_settings(const CookContext& c) {
  io::PointAttributes s;
  s.influence_radius = static_cast<float>(c.number("influence_radius"));
  s.kill_distance = static_cast<float>(c.number("kill_distance"));
  s.weight = static_cast<float>(c.number("weight"));
  s.leaf_chance = static_cast<float>(c.number("leaf_chance"));
  s.cloud = static_cast<std::int32_t>(c.integer("cloud"));
  s.target_tree = static_cast<std::int32_t>(c.integer("target_tree"));
  const auto orders = c.vec2("target_order_range");
  if (orders[0] > orders[1]) {
    c.fail("expected [min, max] with min <= max, got [" + std::to_string(static_cast<long long>(orders[0])) + ", " +
               std::to_string(static_cast<long long>(orders[1])) + "]",
           "target_order_range");
  }
  s.target_order_min = static_cast<std::int32_t>(orders[0]);
  s.target_order_max = static_cast<std::int32_t>(orders[1]);
  return s;
}

}  // namespace scatree::graph
