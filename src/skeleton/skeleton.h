// A branch skeleton: nodes with parents (a forest), and leaf spots along it.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "core/math.h"

namespace scatree::skeleton {

struct LeafSpot {
  std::int32_t node = 0;                  // the node it grows from
  Vec3f position{0.0f};                   // world units
  std::array<float, 4> orientation{0, 0, 0, 1};  // unit quaternion (x, y, z, w)
  float scale = 1.0f;
  std::int32_t type = 0;                  // which leaf shape, 0 .. leaf types - 1
};

struct Skeleton {
  std::vector<Vec3d> positions;           // world units
  std::vector<std::int32_t> parent;       // -1 at a root; parents come before their children
  std::vector<std::int32_t> depth;        // segments from the root
  // Branch order: 0 at a root; a node's first child (the lowest index) keeps its order, every later
  // child starts a branch of order + 1. So a node's order counts the forks on its way from the root
  // at which it left the first child's axis (docs/growth.md).
  std::vector<std::int32_t> order;
  std::vector<std::uint8_t> trunk;        // grown while the trunk rule was on
  std::vector<std::int32_t> tree;         // which root the node descends from
  std::vector<std::int32_t> born;         // iteration that added it (0 for roots)
  std::vector<float> radius;              // world units; 0 until pipe_radii
  std::vector<LeafSpot> leaves;
  std::int32_t iterations = 0;
  std::int32_t trees = 0;

  std::size_t size() const { return positions.size(); }
  // Appends a node; returns its index. Its depth and order follow from its parent's.
  std::int32_t add_node(const Vec3d& position, std::int32_t parent_index, bool is_trunk, std::int32_t tree_id,
                        std::int32_t iteration);
  // Throws RuntimeError if arrays disagree, a parent does not precede its child, a node's tree is
  // outside [0, max(trees, 1)), or a value is not finite.
  void validate() const;
  // Children of every node, in ascending order.
  std::vector<std::vector<std::int32_t>> children() const;
  // The unbranched runs, each a node list from a root or branching node along single children to
  // the next branching node or tip, in the order of their second nodes.
  std::vector<std::vector<std::int32_t>> runs() const;

 private:
  // Which nodes have a child, for add_node's order; rebuilt from `parent` when out of step with it.
  std::vector<std::uint8_t> has_child_;
};

// The branch orders that the rule above gives a parent array (parents before their children).
std::vector<std::int32_t> branch_orders(const std::vector<std::int32_t>& parent);

// The cache's form; the reader also takes the form before `order` (orders then follow the rule).
void write_skeleton_binary(const Skeleton& skeleton, std::ostream& out);
Skeleton read_skeleton_binary(std::istream& in);

// Laplacian smoothing that removes the zig-zag of growth at the segment scale: each node moves
// `strength` of the way to the mean of its neighbours (parent and children), all nodes at once,
// `iterations` times. Roots and tips stay where they are.
Skeleton smooth(const Skeleton& input, int iterations, double strength);

// Removes every twig (the nodes from a tip back to, not including, the nearest branching node or
// root) shorter than `min_length` world units, with the leaves on it; repeated `passes` times.
Skeleton prune(const Skeleton& input, double min_length, int passes);

}  // namespace scatree::skeleton

namespace scatree::skeleton {

struct PipeSettings {
  double tip_radius = 0.004;   // world units
  double exponent = 2.4;       // e in r_parent^e = sum of r_child^e
  double root_radius = 0.0;    // > 0: each tree scaled so that its root has this radius
  double min_radius = 0.0;     // clamps, applied last
  double max_radius = 0.0;     // 0: no upper clamp
  // Taper within runs: a run's radius grows linearly (by arc length) from its pipe radius at its
  // top (the next fork or tip) to min((1 + taper) x that, the radius where it leaves its fork) at
  // its base. 0: the pipe model's constant radius along a run.
  double taper = 0.0;
  // Root flare: `flare_lobes` buttress roots at the base of each tree, each a short curved branch
  // from the trunk at flare_height root radii above the root, down to the ground (the root's
  // height) flare root radii out from the trunk's surface. They are nodes of the skeleton (trunk
  // nodes of the root's tree, appended after the others), so the level set's fillet blends them
  // into the trunk. 0: none.
  double flare = 0.0;
  double flare_height = 3.0;
  int flare_lobes = 5;
};

// Pipe-model radii (Shinozaki et al.): tips get tip_radius, every other node the e-norm of its
// children's radii; then the taper, the root scale, the clamps and the flare. Returns a copy with
// `radius` filled in. Along every path from a root to a tip the radius never grows.
Skeleton pipe_radii(const Skeleton& input, const PipeSettings& settings);

}  // namespace scatree::skeleton
