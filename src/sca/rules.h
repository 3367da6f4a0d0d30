// The primitives of the growth rules that both grow() and the test suite's reference use: the
// random draws (each from a stream keyed by purpose and position in the run, so the order in
// which threads compute them does not matter), direction finishing, obstacle placement, leaf
// spots and self-generated clouds. See docs/growth.md.
#pragma once

#include <optional>

#include "core/random.h"
#include "sca/growth.h"

namespace scatree::sca::rules {

enum class Purpose : std::uint64_t { kSegment = 1, kBias = 2, kWobble = 3, kLeaves = 4, kCloud = 5, kSucker = 6 };

RandomStream stream(std::uint64_t seed, Purpose purpose, std::uint64_t a, std::uint64_t b = 0);
Vec3d random_unit_vector(RandomStream& random);

// D for an iteration (1-based).
double segment_length(const GrowthSettings& s, int iteration);
// g for an iteration: the fixed bias plus the dynamic component of its epoch.
Vec3d bias(const GrowthSettings& s, int iteration);
// Whether D or g may differ from the previous iteration's.
bool step_changes(const GrowthSettings& s, int iteration);
// The trunk wobble added to a trunk node's direction.
Vec3d wobble(const GrowthSettings& s, int iteration, std::int32_t node);

// n is the weighted sum of unit vectors to the node's points, `first` the term of its
// lowest-index point. Returns n / |n|, or first / |first| when n vanishes.
Vec3d attraction_direction(const Vec3d& n, const Vec3d& first);
// (n^ + g + wobble) / |...|, or n^ when that sum vanishes.
Vec3d finish_direction(const Vec3d& n_hat, const Vec3d& g, const Vec3d& wobble);

// Whether the branching angle limits anything ([0, 180] does not).
inline bool limits_branch_angle(const GrowthSettings& s) { return s.branch_angle_min > 0 || s.branch_angle_max < 180; }
// `direction` (unit) bent, in the plane it spans with `axis` (unit, the parent segment's direction),
// to the nearer bound of the settings' angle range when its angle to `axis` is outside it; else
// returned unchanged. Along or against the axis (sideways part <= 1e-9), it is bent towards
// any_perpendicular(axis): axis x X, or axis x Y when the axis is nearly along X.
Vec3d limit_branch_angle(const Vec3d& direction, const Vec3d& axis, const GrowthSettings& s);
// The unit direction of the segment that ends at `node`, or nothing at a root or a zero-length segment.
std::optional<Vec3d> segment_direction(const skeleton::Skeleton& tree, std::int32_t node);

// Whether point i attracts, joins and is killed by a node of this tree and branch order.
inline bool targets(const io::PointCloud& p, std::size_t i, std::int32_t tree, std::int32_t order) {
  return (p.target_tree[i] == io::kAnyTree || p.target_tree[i] == tree) && order >= p.target_order_min[i] &&
         order <= p.target_order_max[i];
}

// The child of `v` at distance D along `direction`, kept out of the obstacle: deflected once
// along the obstacle's surface, or dropped.
std::optional<Vec3d> place_child(const Vec3d& v, const Vec3d& direction, double D, const ObstacleField* obstacle);
// A deflected direction leans this much (against a unit direction) away from the obstacle.
inline constexpr double kOutwardLean = 0.25;
// Two children closer than this fraction of D coincide.
inline constexpr double kCoincide = 1e-3;

// Whether suckers grow in this iteration (1-based).
bool sucker_iteration(const GrowthSettings& s, int iteration);
// The spots of the suckers that input root `root` (at `base`) grows in `iteration`: sucker_count
// points uniform in the disc of sucker_radius round the root in its horizontal plane, drawn from
// stream (sucker, iteration, root).
std::vector<Vec3d> sucker_spots(const GrowthSettings& s, int iteration, std::size_t root, const Vec3d& base);

// Leaf spots for point `point` killed by `node` in `iteration`, appended to `out`, if its leaf
// chance draw succeeds.
void spawn_leaves(const GrowthSettings& s, int iteration, std::size_t point, float leaf_chance, std::int32_t node,
                  const Vec3d& node_position, std::vector<skeleton::LeafSpot>& out);

// Self-generating clouds: the tip new growth starts from, and the cloud placed ahead of it.
std::int32_t choose_tip(const skeleton::Skeleton& tree, int spawn_index, std::uint64_t seed);
io::PointCloud spawn_cloud(const GrowthSettings& s, int spawn_index, const skeleton::Skeleton& tree, std::int32_t tip,
                           const io::PointCloud& first_cloud, std::int32_t cloud_id);

// The influence radius and kill distance a point uses (its own, or the settings' defaults).
inline double influence_of(const io::PointCloud& p, std::size_t i, const GrowthSettings& s) {
  return p.influence_radius[i] > 0 ? p.influence_radius[i] : s.influence_radius;
}
inline double kill_of(const io::PointCloud& p, std::size_t i, const GrowthSettings& s) {
  return p.kill_distance[i] > 0 ? p.kill_distance[i] : s.kill_distance;
}

}  // namespace scatree::sca::rules
