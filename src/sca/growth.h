// Space colonization (Runions, Lane and Prusinkiewicz 2007) with the seed thesis's extensions.
// The rules, tie-breaks and random draws are written out in docs/growth.md; grow() implements
// exactly them, and the test suite holds a plain all-points-against-all-nodes reference that
// must agree with it node for node.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/math.h"
#include "io/points.h"
#include "skeleton/skeleton.h"

namespace scatree::sca {

// A signed distance field nodes may not enter (negative inside), such as a level set.
class ObstacleField {
 public:
  virtual ~ObstacleField() = default;
  virtual double distance(const Vec3d& p) const = 0;
  virtual Vec3d gradient(const Vec3d& p) const = 0;
  virtual double step() const = 0;  // how finely a segment is checked, world units
};

enum class CloudShape { kSphere, kBox };

struct CloudSpawnSettings {
  bool enabled = false;
  int max_clouds = 4;
  CloudShape shape = CloudShape::kSphere;
  double size_min = 0.6;  // sphere diameter or box edge, world units
  double size_max = 1.2;
  int points_min = 300;
  int points_max = 800;
  bool inherit = true;  // new clouds take the first cloud's settings; else drawn around the defaults
};

struct LeafSettings {
  int per_spawn = 1;  // leaf spots made when a point with leaf chance dies
  double scale_min = 0.8;
  double scale_max = 1.2;
  int types = 1;
};

struct GrowthSettings {
  double segment_length = 0.05;  // D, world units
  bool dynamic_segment = false;  // a new D in [segment_min, segment_max] every iteration
  double segment_min = 0.03;
  double segment_max = 0.07;
  double influence_radius = 0.4;  // for points whose own is <= 0
  double kill_distance = 0.06;    // for points whose own is <= 0
  Vec3d bias{0.0};                // g, tropism
  int dynamic_bias_interval = 0;  // k: a new random bias component every k iterations (0: off)
  double dynamic_bias_magnitude = 0.0;
  bool trunk = false;
  int trunk_reach_kills = 5;
  double trunk_wobble = 0.0;
  int max_iterations = 1000;
  std::int64_t max_nodes = 2'000'000;
  std::uint64_t max_points = 0;  // budget on points, spawned clouds included; 0: none (RuntimeError past it)
  int max_children = 0;  // 0: unlimited
  // Branching angle: a child that starts a branch (its parent already has a child) leaves its
  // parent's segment at an angle in [min, max]; a direction outside is bent onto the nearer bound.
  // [0, 180]: off.
  double branch_angle_min = 0.0;  // degrees
  double branch_angle_max = 180.0;
  int max_order = 0;  // no node of a higher branch order (skeleton::Skeleton::order); 0: unlimited
  // Layering: a branch that comes down to the ground (the plane y = layering_ground_y) at least
  // layering_min_depth segments from its tree's root roots there: its tip stops, and a new tree
  // (the next tree id) grows from the ground above or below the tip.
  bool layering = false;
  double layering_ground_y = 0.0;  // world units
  int layering_min_depth = 10;     // segments
  // Suckering: at iteration sucker_start, and every sucker_interval iterations after it (0: only
  // then), each input root grows sucker_count shoots: children of the root within sucker_radius of
  // it in its horizontal plane, if some child grew in that iteration. sucker_start 0: off.
  int sucker_start = 0;       // iteration
  int sucker_interval = 0;    // iterations
  int sucker_count = 1;
  double sucker_radius = 0.3;  // world units
  CloudSpawnSettings clouds;
  LeafSettings leaves;
  std::uint64_t seed = 0;  // key of every random stream
};

struct GrowthInput {
  const io::PointCloud* points = nullptr;
  std::vector<Vec3d> roots;
  const ObstacleField* obstacle = nullptr;
};

struct GrowthReport {
  int iterations = 0;
  std::size_t points = 0;  // including spawned clouds
  std::size_t killed = 0;
  int clouds_spawned = 0;
  int layered = 0;  // trees rooted by layering
  int suckers = 0;
  std::string stop_reason;
  bool out_of_reach = false;  // stopped at once: no point within reach and no trunk
};

using GrowthProgress = std::function<void(int iteration, std::size_t live_points, std::size_t nodes)>;

// Throws RuntimeError for no roots, a root inside the obstacle, or non-finite input.
skeleton::Skeleton grow(const GrowthInput& input, const GrowthSettings& settings, GrowthReport* report = nullptr,
                        const GrowthProgress& progress = {});

}  // namespace scatree::sca
