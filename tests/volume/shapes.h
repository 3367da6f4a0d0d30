// Test meshes and an independent inside test: the generalized winding number, summed exactly
// over every triangle (van Oosterom and Strackee's solid angle).
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "io/mesh.h"

namespace scatree::test {

inline io::Mesh torus_mesh(double major, double minor, int around, int tube, Vec3d offset = Vec3d(0)) {
  io::Mesh mesh;
  for (int i = 0; i < around; ++i) {
    const double u = 2 * M_PI * i / around;
    for (int j = 0; j < tube; ++j) {
      const double v = 2 * M_PI * j / tube;
      const double r = major + minor * std::cos(v);
      mesh.positions.emplace_back(static_cast<float>(r * std::cos(u) + offset.x), static_cast<float>(minor * std::sin(v) + offset.y),
                                  static_cast<float>(r * std::sin(u) + offset.z));
    }
  }
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>(((i + around) % around) * tube + (j + tube) % tube); };
  for (int i = 0; i < around; ++i) {
    for (int j = 0; j < tube; ++j) {
      // Counter-clockwise seen from outside.
      mesh.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j)});
      mesh.triangles.push_back({at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)});
    }
  }
  return mesh;
}

// A lumpy ball about `radius` across: an icosahedron subdivided `levels` times (20 * 4^levels
// triangles), each vertex pushed out along its direction by a smooth bump.
inline io::Mesh blob_mesh(double radius, int levels) {
  const double g = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3d> points = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                               {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  for (Vec3d& p : points) p.normalize();
  std::vector<io::Triangle> faces = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                     {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                     {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoints;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const std::pair<std::uint32_t, std::uint32_t> key(std::min(a, b), std::max(a, b));
      const auto found = midpoints.find(key);
      if (found != midpoints.end()) return found->second;
      points.push_back((points[a] + points[b]).normalized());
      return midpoints[key] = static_cast<std::uint32_t>(points.size() - 1);
    };
    std::vector<io::Triangle> finer;
    for (const io::Triangle& t : faces) {
      const std::uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      finer.push_back({t[0], ab, ca});
      finer.push_back({t[1], bc, ab});
      finer.push_back({t[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    faces = std::move(finer);
  }
  io::Mesh mesh;
  for (const Vec3d& d : points) {
    const double bump = 1 + 0.12 * std::sin(3 * d.x + 0.5) * std::cos(2 * d.y) + 0.08 * std::sin(4 * d.z + 1);
    const Vec3d p = d * (radius * bump);
    mesh.positions.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
  }
  mesh.triangles = std::move(faces);
  return mesh;
}

inline double winding_number(const io::Mesh& mesh, const Vec3d& p) {
  double total = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3d a = Vec3d(mesh.positions[t[0]]) - p, b = Vec3d(mesh.positions[t[1]]) - p, c = Vec3d(mesh.positions[t[2]]) - p;
    const double la = a.length(), lb = b.length(), lc = c.length();
    const double numerator = a ^ (b % c);
    const double denominator = la * lb * lc + (a ^ b) * lc + (b ^ c) * la + (c ^ a) * lb;
    total += 2 * std::atan2(numerator, denominator);
  }
  return total / (4 * M_PI);
}

inline double distance_to_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5.
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab ^ ap, d2 = ac ^ ap;
  if (d1 <= 0 && d2 <= 0) return (p - a).length();
  const Vec3d bp = p - b;
  const double d3 = ab ^ bp, d4 = ac ^ bp;
  if (d3 >= 0 && d4 <= d3) return (p - b).length();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).length();
  const Vec3d cp = p - c;
  const double d5 = ab ^ cp, d6 = ac ^ cp;
  if (d6 >= 0 && d5 <= d6) return (p - c).length();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).length();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).length();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).length();
}

inline double distance_to_mesh(const io::Mesh& mesh, const Vec3d& p) {
  double best = 1e300;
  for (const auto& t : mesh.triangles) {
    best = std::min(best, distance_to_triangle(p, Vec3d(mesh.positions[t[0]]), Vec3d(mesh.positions[t[1]]), Vec3d(mesh.positions[t[2]])));
  }
  return best;
}

inline double signed_volume(const io::Mesh& mesh) {
  double volume = 0;
  for (const auto& t : mesh.triangles) {
    volume += (Vec3d(mesh.positions[t[0]]) ^ (Vec3d(mesh.positions[t[1]]) % Vec3d(mesh.positions[t[2]]))) / 6.0;
  }
  return volume;
}

}  // namespace scatree::test
