#include "sca/rules.h"

#include <algorithm>
#include <cmath>

#include "core/hash.h"

namespace scatree::sca::rules {

RandomStream stream(std::uint64_t seed, Purpose purpose, std::uint64_t a, std::uint64_t b) {
  const std::uint64_t key[3] = {seed, static_cast<std::uint64_t>(purpose), a};
  const std::uint64_t family = hash64(std::string_view(reinterpret_cast<const char*>(key), sizeof(key)));
  return RandomStream::substream(family, b);
}

Vec3d random_unit_vector(RandomStream& random) {
  // Marsaglia: uniform on the sphere from two uniforms.
  while (true) {
    const double u = random.uniform(-1.0, 1.0), v = random.uniform(-1.0, 1.0);
    const double s = u * u + v * v;
    if (s >= 1.0 || s == 0.0) continue;
    const double k = 2.0 * std::sqrt(1.0 - s);
    return Vec3d(u * k, v * k, 1.0 - 2.0 * s);
  }
}

double segment_length(const GrowthSettings& s, int iteration) {
  if (!s.dynamic_segment) return s.segment_length;
  RandomStream random = stream(s.seed, Purpose::kSegment, static_cast<std::uint64_t>(iteration));
  return random.uniform(s.segment_min, s.segment_max);
}

Vec3d bias(const GrowthSettings& s, int iteration) {
  if (s.dynamic_bias_interval <= 0 || s.dynamic_bias_magnitude == 0.0) return s.bias;
  const auto epoch = static_cast<std::uint64_t>((iteration - 1) / s.dynamic_bias_interval);
  RandomStream random = stream(s.seed, Purpose::kBias, epoch);
  return s.bias + random_unit_vector(random) * s.dynamic_bias_magnitude;
}

bool step_changes(const GrowthSettings& s, int iteration) {
  if (s.dynamic_segment) return true;
  return s.dynamic_bias_interval > 0 && s.dynamic_bias_magnitude != 0.0 && (iteration - 1) % s.dynamic_bias_interval == 0;
}

Vec3d wobble(const GrowthSettings& s, int iteration, std::int32_t node) {
  if (s.trunk_wobble == 0.0) return Vec3d(0.0);
  RandomStream random = stream(s.seed, Purpose::kWobble, static_cast<std::uint64_t>(iteration), static_cast<std::uint64_t>(node));
  return random_unit_vector(random) * s.trunk_wobble;
}

Vec3d attraction_direction(const Vec3d& n, const Vec3d& first) {
  const double length = n.length();
  if (length > 1e-12) return n / length;
  return first / first.length();
}

Vec3d finish_direction(const Vec3d& n_hat, const Vec3d& g, const Vec3d& wobble) {
  const Vec3d sum = n_hat + g + wobble;
  const double length = sum.length();
  return length > 1e-12 ? sum / length : n_hat;
}

Vec3d limit_branch_angle(const Vec3d& direction, const Vec3d& axis, const GrowthSettings& s) {
  const double along = std::clamp(direction ^ axis, -1.0, 1.0);
  const double angle = std::acos(along) * 180.0 / kPi;
  if (angle >= s.branch_angle_min && angle <= s.branch_angle_max) return direction;
  const double bound = radians(std::clamp(angle, s.branch_angle_min, s.branch_angle_max));
  Vec3d side = direction - axis * along;
  const double side_length = side.length();
  side = side_length > 1e-9 ? side / side_length : any_perpendicular(axis);
  return (axis * std::cos(bound) + side * std::sin(bound)).normalized();
}

std::optional<Vec3d> segment_direction(const skeleton::Skeleton& tree, std::int32_t node) {
  const std::int32_t up = tree.parent[static_cast<std::size_t>(node)];
  if (up < 0) return std::nullopt;
  const Vec3d d = tree.positions[static_cast<std::size_t>(node)] - tree.positions[static_cast<std::size_t>(up)];
  const double length = d.length();
  if (!(length > 1e-12)) return std::nullopt;
  return d / length;
}

namespace {

bool clear(const Vec3d& v, const Vec3d& c, double D, const ObstacleField& obstacle) {
  const int steps = std::max(1, static_cast<int>(std::ceil(D / obstacle.step())));
  for (int i = 1; i <= steps; ++i) {
    if (!(obstacle.distance(v + (c - v) * (static_cast<double>(i) / steps)) > 0.0)) return false;
  }
  return true;
}

}  // namespace

std::optional<Vec3d> place_child(const Vec3d& v, const Vec3d& direction, double D, const ObstacleField* obstacle) {
  const Vec3d c = v + direction * D;
  if (!obstacle || clear(v, c, D, *obstacle)) return c;
  Vec3d normal = obstacle->gradient(c);
  if (normal.length() < 1e-12) normal = obstacle->gradient(v);
  if (normal.length() < 1e-12) return std::nullopt;
  normal.normalize();
  // Deflected: the component into the obstacle removed and a slight outward lean added, so a
  // branch creeps around a convex obstacle instead of stopping at it.
  const double into = direction ^ normal;
  Vec3d along = direction - normal * std::min(into, 0.0);
  if (along.length() < 1e-6) {
    // Head-on: slide along the surface in a fixed direction perpendicular to the normal.
    along = normal % (std::fabs(normal.x) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0));
  }
  along = along.normalized() + normal * kOutwardLean;
  along.normalize();
  const Vec3d deflected = v + along * D;
  if (clear(v, deflected, D, *obstacle)) return deflected;
  return std::nullopt;
}

bool sucker_iteration(const GrowthSettings& s, int iteration) {
  if (s.sucker_start <= 0 || iteration < s.sucker_start) return false;
  if (s.sucker_interval <= 0) return iteration == s.sucker_start;
  return (iteration - s.sucker_start) % s.sucker_interval == 0;
}

std::vector<Vec3d> sucker_spots(const GrowthSettings& s, int iteration, std::size_t root, const Vec3d& base) {
  RandomStream random = stream(s.seed, Purpose::kSucker, static_cast<std::uint64_t>(iteration), root);
  std::vector<Vec3d> spots;
  for (int k = 0; k < s.sucker_count; ++k) {
    // Uniform by area: the radius is the square root of a uniform fraction.
    const double distance = s.sucker_radius * std::sqrt(random.uniform());
    const double angle = random.uniform() * 2 * kPi;
    spots.push_back(base + Vec3d(distance * std::cos(angle), 0.0, distance * std::sin(angle)));
  }
  return spots;
}

void spawn_leaves(const GrowthSettings& s, int iteration, std::size_t point, float leaf_chance, std::int32_t node,
                  const Vec3d& node_position, std::vector<skeleton::LeafSpot>& out) {
  if (!(leaf_chance > 0.0f) || s.leaves.per_spawn <= 0) return;
  RandomStream random = stream(s.seed, Purpose::kLeaves, static_cast<std::uint64_t>(iteration), point);
  if (!(random.uniform() < leaf_chance)) return;
  for (int k = 0; k < s.leaves.per_spawn; ++k) {
    skeleton::LeafSpot leaf;
    leaf.node = node;
    leaf.position = Vec3f(node_position);
    // A uniform random rotation (Shoemake).
    const double u1 = random.uniform(), u2 = random.uniform() * 2 * kPi, u3 = random.uniform() * 2 * kPi;
    const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    leaf.orientation = {static_cast<float>(a * std::sin(u2)), static_cast<float>(a * std::cos(u2)),
                        static_cast<float>(b * std::sin(u3)), static_cast<float>(b * std::cos(u3))};
    leaf.scale = static_cast<float>(random.uniform(s.leaves.scale_min, s.leaves.scale_max));
    leaf.type = static_cast<std::int32_t>(random.uniform_int(static_cast<std::uint64_t>(std::max(1, s.leaves.types))));
    out.push_back(leaf);
  }
}

std::int32_t choose_tip(const skeleton::Skeleton& tree, int spawn_index, std::uint64_t seed) {
  // Among the tips born last, one drawn at random.
  std::vector<char> has_child(tree.size(), 0);
  for (std::int32_t p : tree.parent) {
    if (p >= 0) has_child[static_cast<std::size_t>(p)] = 1;
  }
  std::int32_t newest = -1;
  for (std::size_t i = 0; i < tree.size(); ++i) {
    if (!has_child[i]) newest = std::max(newest, tree.born[i]);
  }
  std::vector<std::int32_t> tips;
  for (std::size_t i = 0; i < tree.size(); ++i) {
    if (!has_child[i] && tree.born[i] == newest) tips.push_back(static_cast<std::int32_t>(i));
  }
  RandomStream random = stream(seed, Purpose::kCloud, static_cast<std::uint64_t>(spawn_index), 0);
  return tips[random.uniform_int(tips.size())];
}

io::PointCloud spawn_cloud(const GrowthSettings& s, int spawn_index, const skeleton::Skeleton& tree, std::int32_t tip,
                           const io::PointCloud& first_cloud, std::int32_t cloud_id) {
  RandomStream random = stream(s.seed, Purpose::kCloud, static_cast<std::uint64_t>(spawn_index), 1);
  const CloudSpawnSettings& c = s.clouds;
  const double size = random.uniform(c.size_min, c.size_max);
  const int count = c.points_min + static_cast<int>(random.uniform_int(static_cast<std::uint64_t>(c.points_max - c.points_min + 1)));
  float influence, kill, weight = 1.0f, leaf = 0.0f;
  if (c.inherit && first_cloud.size() > 0) {
    influence = static_cast<float>(influence_of(first_cloud, 0, s));
    kill = static_cast<float>(kill_of(first_cloud, 0, s));
    weight = first_cloud.weight[0] > 0 ? first_cloud.weight[0] : 1.0f;
    leaf = first_cloud.leaf_chance[0];
  } else {
    influence = static_cast<float>(s.influence_radius * random.uniform(0.5, 1.5));
    kill = static_cast<float>(s.kill_distance * random.uniform(0.5, 1.5));
    leaf = first_cloud.size() > 0 ? first_cloud.leaf_chance[0] : 0.0f;
  }
  const Vec3d& tip_position = tree.positions[static_cast<std::size_t>(tip)];
  const std::int32_t up = tree.parent[static_cast<std::size_t>(tip)];
  Vec3d direction = up >= 0 ? tip_position - tree.positions[static_cast<std::size_t>(up)] : Vec3d(0, 1, 0);
  if (direction.length() < 1e-12) direction = Vec3d(0, 1, 0);
  direction.normalize();
  // The cloud's near side lies half an influence radius ahead of the tip, within its reach.
  const Vec3d centre = tip_position + direction * (size / 2 + 0.5 * influence);
  io::PointCloud cloud;
  cloud.reserve(static_cast<std::size_t>(count));
  while (cloud.size() < static_cast<std::size_t>(count)) {
    const Vec3d q(random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5));
    if (c.shape == CloudShape::kSphere && q.length2() > 0.25) continue;
    cloud.push_back(Vec3f(centre + q * size), influence, kill, weight, leaf, cloud_id);
  }
  return cloud;
}

}  // namespace scatree::sca::rules
