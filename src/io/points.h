// Attraction points: positions plus the per-point settings the growth engine reads. Each cloud
// that a scatter node makes stamps its own settings on its points, so merged clouds keep theirs.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "core/math.h"

namespace scatree::io {

// A point's targets: the tree nodes it attracts, is associated with and is killed by (the others do
// not see it). kAnyTree and [0, kAnyOrder] target every node (docs/growth.md).
inline constexpr std::int32_t kAnyTree = -1;
inline constexpr std::int32_t kAnyOrder = std::numeric_limits<std::int32_t>::max();

// The settings one point carries; a cloud made by one node stamps the same on all its points.
// An influence radius or kill distance of 0 (or less) is none of the point's own: the growth's
// settings apply (sca::GrowthSettings, sca_grow's parameters).
struct PointAttributes {
  float influence_radius = 0.0f;
  float kill_distance = 0.0f;
  float weight = 1.0f;
  float leaf_chance = 0.0f;
  std::int32_t cloud = 0;
  std::int32_t target_tree = kAnyTree;  // the tree id (a root's index) whose nodes it targets
  std::int32_t target_order_min = 0;    // the branch orders it targets, inclusive
  std::int32_t target_order_max = kAnyOrder;
};

struct PointCloud {
  std::vector<Vec3f> positions;           // world units
  std::vector<float> influence_radius;    // d_i, world units
  std::vector<float> kill_distance;       // d_k, world units
  std::vector<float> weight;              // w(s); negative repels
  std::vector<float> leaf_chance;         // probability in [0, 1] that a killing node spawns leaves
  std::vector<std::int32_t> cloud;        // which cloud the point came from
  std::vector<std::int32_t> target_tree;  // kAnyTree, or the one tree whose nodes it targets
  std::vector<std::int32_t> target_order_min, target_order_max;  // the branch orders it targets

  std::size_t size() const { return positions.size(); }
  void reserve(std::size_t n);
  void push_back(const Vec3f& p, float influence, float kill, float w, float leaf, std::int32_t cloud_id,
                 std::int32_t tree = kAnyTree, std::int32_t order_min = 0, std::int32_t order_max = kAnyOrder);
  void push_back(const Vec3f& p, const PointAttributes& a) {
    push_back(p, a.influence_radius, a.kill_distance, a.weight, a.leaf_chance, a.cloud, a.target_tree,
              a.target_order_min, a.target_order_max);
  }
  void append(const PointCloud& other);
  // Whether some point targets fewer than all nodes.
  bool has_targets() const;
  // Throws RuntimeError naming the first point with a non-finite value, mismatched arrays, or
  // targets that are not a tree id >= -1 and an order range 0 <= min <= max.
  void validate() const;
};

// The per-point attribute names, as written to PLY and .vdb files.
inline const char* const kPointFloatAttributes[] = {"influence_radius", "kill_distance", "weight", "leaf_chance"};
inline const char* const kPointCloudAttribute = "cloud";
inline const char* const kPointTargetAttributes[] = {"target_tree", "target_order_min", "target_order_max"};

// The cache's form; the reader also takes the form before targets (every point targets all nodes).
void write_points_binary(const PointCloud& points, std::ostream& out);
PointCloud read_points_binary(std::istream& in);

}  // namespace scatree::io
