// Attraction points: positions plus the per-point settings the growth engine reads. Each cloud
// that a scatter node makes stamps its own settings on its points, so merged clouds keep theirs.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/math.h"

namespace scatree::io {

// The settings one point carries; a cloud made by one node stamps the same on all its points.
// An influence radius or kill distance of 0 (or less) is none of the point's own: the growth's
// settings apply (sca::GrowthSettings, sca_grow's parameters).
struct PointAttributes {
  float influence_radius = 0.0f;
  float kill_distance = 0.0f;
  float weight = 1.0f;
  float leaf_chance = 0.0f;
  std::int32_t cloud = 0;
};

struct PointCloud {
  std::vector<Vec3f> positions;           // world units
  std::vector<float> influence_radius;    // d_i, world units
  std::vector<float> kill_distance;       // d_k, world units
  std::vector<float> weight;              // w(s); negative repels
  std::vector<float> leaf_chance;         // probability in [0, 1] that a killing node spawns leaves
  std::vector<std::int32_t> cloud;        // which cloud the point came from

  std::size_t size() const { return positions.size(); }
  void reserve(std::size_t n);
  void push_back(const Vec3f& p, float influence, float kill, float w, float leaf, std::int32_t cloud_id);
  void push_back(const Vec3f& p, const PointAttributes& a) {
    push_back(p, a.influence_radius, a.kill_distance, a.weight, a.leaf_chance, a.cloud);
  }
  void append(const PointCloud& other);
  // Throws RuntimeError naming the first point with a non-finite value or mismatched arrays.
  void validate() const;
};

// The per-point attribute names, as written to PLY and .vdb files.
inline const char* const kPointFloatAttributes[] = {"influence_radius", "kill_distance", "weight", "leaf_chance"};
inline const char* const kPointCloudAttribute = "cloud";

void write_points_binary(const PointCloud& points, std::ostream& out);
PointCloud read_points_binary(std::istream& in);

}  // namespace scatree::io
