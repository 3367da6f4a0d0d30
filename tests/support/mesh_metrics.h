// Mesh measures shared by the tests and the benchmarks, written here independently of the code
// they measure. Header-only and free of GoogleTest, so benchmarks include it too.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "io/mesh.h"

namespace scatree::test {

// The fraction of edges (by index, each once) whose two faces meet at more than `degrees`.
inline double sharp_edge_fraction(const io::Mesh& mesh, double degrees) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> faces_of;
  std::vector<Vec3d> normal(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
    normal[f] = ((b - a) % (c - a)).normalized();
    for (int k = 0; k < 3; ++k) faces_of[std::minmax(t[k], t[(k + 1) % 3])].push_back(f);
  }
  std::size_t sharp = 0;
  const double limit = std::cos(degrees * M_PI / 180.0);
  for (const auto& [edge, faces] : faces_of) {
    if (faces.size() == 2 && (normal[faces[0]] ^ normal[faces[1]]) < limit) ++sharp;
  }
  return static_cast<double>(sharp) / static_cast<double>(faces_of.size());
}

}  // namespace scatree::test
