#include "meshing/cleanup.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

namespace scatree::meshing {
namespace {

std::uint32_t find(std::vector<std::uint32_t>& parent, std::uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

}  // namespace

std::vector<std::uint32_t> pieces_of(const io::Mesh& mesh) {
  std::vector<std::uint32_t> parent(mesh.positions.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const auto& t : mesh.triangles) {
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t a = find(parent, t[0]), b = find(parent, t[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  for (std::uint32_t v = 0; v < parent.size(); ++v) parent[v] = find(parent, v);
  return parent;
}

CleanupReport clean_up(io::Mesh& mesh, std::size_t min_component_faces) {
  CleanupReport report;
  drop_small_pieces(mesh, min_component_faces, report);
  separate_coincident_vertices(mesh, report);
  return report;
}

void drop_small_pieces(io::Mesh& mesh, std::size_t min_component_faces, CleanupReport& report, double min_volume) {
  const std::size_t n = mesh.positions.size();
  if (n == 0) return;

  const std::vector<std::uint32_t> piece = pieces_of(mesh);
  std::vector<std::size_t> faces_of(n, 0);
  for (const auto& t : mesh.triangles) faces_of[piece[t[0]]]++;
  const std::size_t largest = static_cast<std::size_t>(std::max_element(faces_of.begin(), faces_of.end()) - faces_of.begin());
  // Each piece's signed volume, from its own first vertex (named after it) so that a tiny piece
  // far from the origin keeps its digits. Only a closed piece has one: a small one is a speck
  // only if each of its edges is in two faces.
  std::vector<char> speck;
  if (min_volume > 0) {
    std::vector<double> volume_of(n, 0.0);
    for (const auto& t : mesh.triangles) {
      const std::uint32_t r = piece[t[0]];
      const Vec3d o(mesh.positions[r]);
      const Vec3d a = Vec3d(mesh.positions[t[0]]) - o, b = Vec3d(mesh.positions[t[1]]) - o, c = Vec3d(mesh.positions[t[2]]) - o;
      volume_of[r] += (a ^ (b % c)) / 6;
    }
    speck.assign(n, 0);
    for (std::size_t r = 0; r < n; ++r) speck[r] = faces_of[r] > 0 && r != largest && std::fabs(volume_of[r]) < min_volume;
    std::vector<std::uint64_t> edges;  // of the small pieces alone
    for (const auto& t : mesh.triangles) {
      if (!speck[piece[t[0]]]) continue;
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t u = t[k], v = t[(k + 1) % 3];
        edges.push_back((std::uint64_t(std::min(u, v)) << 32) | std::max(u, v));
      }
    }
    std::sort(edges.begin(), edges.end());
    for (std::size_t e = 0; e < edges.size();) {
      std::size_t run = e + 1;
      while (run < edges.size() && edges[run] == edges[e]) ++run;
      if (run - e != 2) speck[piece[static_cast<std::uint32_t>(edges[e] >> 32)]] = 0;  // open: kept
      e = run;
    }
  }
  std::vector<char> keep_root(n, 0);
  for (std::size_t r = 0; r < n; ++r) {
    if (faces_of[r] == 0) continue;
    if ((faces_of[r] >= min_component_faces && (speck.empty() || !speck[r])) || r == largest) {
      keep_root[r] = 1;
    } else {
      report.removed_components++;
      report.removed_faces += faces_of[r];
    }
  }
  if (report.removed_components > 0) {
    std::vector<std::uint32_t> remap(n, UINT32_MAX);
    io::Mesh kept;
    for (std::size_t v = 0; v < n; ++v) {
      if (!keep_root[piece[v]]) continue;
      remap[v] = static_cast<std::uint32_t>(kept.positions.size());
      kept.positions.push_back(mesh.positions[v]);
      if (!mesh.normals.empty()) kept.normals.push_back(mesh.normals[v]);
      if (!mesh.uvs.empty()) kept.uvs.push_back(mesh.uvs[v]);
    }
    for (const auto& t : mesh.triangles) {
      if (remap[t[0]] != UINT32_MAX) kept.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    }
    mesh = std::move(kept);
  }
}

void separate_coincident_vertices(io::Mesh& mesh, CleanupReport& report) {
  // Vertices sharing one position: sorted by position, runs of equal ones.
  std::vector<std::uint32_t> order(mesh.positions.size());
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](std::uint32_t v) {
    const Vec3f& p = mesh.positions[v];
    return std::array<float, 3>{p.x, p.y, p.z};
  };
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
  std::vector<char> shared(mesh.positions.size(), 0);
  bool any = false;
  for (std::size_t i = 1; i < order.size(); ++i) {
    if (key(order[i]) == key(order[i - 1])) shared[order[i]] = shared[order[i - 1]] = 1, any = true;
  }
  if (!any) return;
  std::vector<Vec3d> sum(mesh.positions.size(), Vec3d(0.0));
  std::vector<int> count(mesh.positions.size(), 0);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = t[k];
      if (!shared[v]) continue;
      // Each edge is seen from both of its faces, so every neighbour counts twice: no matter.
      sum[v] += Vec3d(mesh.positions[t[(k + 1) % 3]]) + Vec3d(mesh.positions[t[(k + 2) % 3]]);
      count[v] += 2;
    }
  }
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!shared[v] || count[v] == 0) continue;
    const Vec3d p(mesh.positions[v]);
    const Vec3d centroid = sum[v] / static_cast<double>(count[v]);
    mesh.positions[v] = Vec3f(p + (centroid - p) * 0.01);
    report.separated_vertices++;
  }
}

}  // namespace scatree::meshing
