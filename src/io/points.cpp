#include "io/points.h"

#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>

#include "core/binary.h"
#include "core/error.h"

namespace scatree::io {
namespace {

constexpr char kMagic[8] = {'S', 'C', 'T', 'P', 'N', 'T', 'S', '2'};
// Before targets: the same arrays without the last three.
constexpr char kMagicWithoutTargets[8] = {'S', 'C', 'T', 'P', 'N', 'T', 'S', '1'};

}  // namespace

void PointCloud::reserve(std::size_t n) {
  positions.reserve(n);
  influence_radius.reserve(n);
  kill_distance.reserve(n);
  weight.reserve(n);
  leaf_chance.reserve(n);
  cloud.reserve(n);
  target_tree.reserve(n);
  target_order_min.reserve(n);
  target_order_max.reserve(n);
}

void PointCloud::push_back(const Vec3f& p, float influence, float kill, float w, float leaf, std::int32_t cloud_id,
                           std::int32_t tree, std::int32_t order_min, std::int32_t order_max) {
  positions.push_back(p);
  influence_radius.push_back(influence);
  kill_distance.push_back(kill);
  weight.push_back(w);
  leaf_chance.push_back(leaf);
  cloud.push_back(cloud_id);
  target_tree.push_back(tree);
  target_order_min.push_back(order_min);
  target_order_max.push_back(order_max);
}

void PointCloud::append(const PointCloud& other) {
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  influence_radius.insert(influence_radius.end(), other.influence_radius.begin(), other.influence_radius.end());
  kill_distance.insert(kill_distance.end(), other.kill_distance.begin(), other.kill_distance.end());
  weight.insert(weight.end(), other.weight.begin(), other.weight.end());
  leaf_chance.insert(leaf_chance.end(), other.leaf_chance.begin(), other.leaf_chance.end());
  cloud.insert(cloud.end(), other.cloud.begin(), other.cloud.end());
  target_tree.insert(target_tree.end(), other.target_tree.begin(), other.target_tree.end());
  target_order_min.insert(target_order_min.end(), other.target_order_min.begin(), other.target_order_min.end());
  target_order_max.insert(target_order_max.end(), other.target_order_max.begin(), other.target_order_max.end());
}

bool PointCloud::has_targets() const {
  for (std::size_t i = 0; i < size(); ++i) {
    if (target_tree[i] != kAnyTree || target_order_min[i] > 0 || target_order_max[i] != kAnyOrder) return true;
  }
  return false;
}

void PointCloud::validate() const {
  const std::size_t n = positions.size();
  if (influence_radius.size() != n || kill_distance.size() != n || weight.size() != n || leaf_chance.size() != n ||
      cloud.size() != n || target_tree.size() != n || target_order_min.size() != n || target_order_max.size() != n) {
    throw RuntimeError("point attributes do not match the number of points");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw RuntimeError("point " + std::to_string(i) + " has a non-finite coordinate (NaN or infinity)");
    }
    if (!std::isfinite(influence_radius[i]) || !std::isfinite(kill_distance[i]) || !std::isfinite(weight[i]) ||
        !std::isfinite(leaf_chance[i])) {
      throw RuntimeError("point " + std::to_string(i) + " has a non-finite attribute");
    }
    if (target_tree[i] < kAnyTree) {
      throw RuntimeError("point " + std::to_string(i) + " targets tree " + std::to_string(target_tree[i]) +
                         ", expected a tree id >= 0, or -1 for any");
    }
    if (target_order_min[i] < 0 || target_order_min[i] > target_order_max[i]) {
      throw RuntimeError("point " + std::to_string(i) + " targets orders [" + std::to_string(target_order_min[i]) + ", " +
                         std::to_string(target_order_max[i]) + "], expected 0 <= min <= max");
    }
  }
}

void write_points_binary(const PointCloud& points, std::ostream& out) {
  out.write(kMagic, sizeof(kMagic));
  write_array(out, points.positions);
  write_array(out, points.influence_radius);
  write_array(out, points.kill_distance);
  write_array(out, points.weight);
  write_array(out, points.leaf_chance);
  write_array(out, points.cloud);
  write_array(out, points.target_tree);
  write_array(out, points.target_order_min);
  write_array(out, points.target_order_max);
}

PointCloud read_points_binary(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  const bool targets = in && std::memcmp(magic, kMagic, sizeof(kMagic)) == 0;
  if (!targets && !(in && std::memcmp(magic, kMagicWithoutTargets, sizeof(kMagic)) == 0)) throw RuntimeError("not point data");
  PointCloud points;
  read_array(in, points.positions, "point data");
  read_array(in, points.influence_radius, "point data");
  read_array(in, points.kill_distance, "point data");
  read_array(in, points.weight, "point data");
  read_array(in, points.leaf_chance, "point data");
  read_array(in, points.cloud, "point data");
  if (targets) {
    read_array(in, points.target_tree, "point data");
    read_array(in, points.target_order_min, "point data");
    read_array(in, points.target_order_max, "point data");
  } else {
    points.target_tree.assign(points.size(), kAnyTree);
    points.target_order_min.assign(points.size(), 0);
    points.target_order_max.assign(points.size(), kAnyOrder);
  }
  points.validate();
  return points;
}

}  // namespace scatree::io
