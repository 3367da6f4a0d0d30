// The translation unit that includes CGAL's self-intersection test.
#include "meshing/mesh_checks.h"

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <unordered_map>

namespace scatree::meshing {
namespace {

struct Welded {
  std::vector<Vec3f> positions;
  std::vector<io::Triangle> triangles;
};

Welded weld(const io::Mesh& mesh) {
  Welded out;
  std::map<std::array<float, 3>, std::uint32_t> index;
  std::vector<std::uint32_t> remap(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    auto [it, added] = index.emplace(std::array<float, 3>{p.x, p.y, p.z}, static_cast<std::uint32_t>(out.positions.size()));
    if (added) out.positions.push_back(p);
    remap[i] = it->second;
  }
  for (const auto& t : mesh.triangles) out.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  return out;
}

std::uint32_t find(std::vector<std::uint32_t>& parent, std::uint32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

}  // namespace

MeshReport check_mesh(const io::Mesh& mesh, bool self_intersection) {
  const Welded w = weld(mesh);
  MeshReport r;
  r.vertices = w.positions.size();
  r.faces = w.triangles.size();
  std::unordered_map<std::uint64_t, int> edges;
  auto edge_key = [](std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
  };
  std::vector<std::uint32_t> parent(w.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : w.triangles) {
    for (int k = 0; k < 3; ++k) {
      edges[edge_key(t[k], t[(k + 1) % 3])]++;
      parent[find(parent, t[k])] = find(parent, t[(k + 1) % 3]);
    }
    const Vec3d a(w.positions[t[0]]), b(w.positions[t[1]]), c(w.positions[t[2]]);
    r.volume += (a ^ (b % c)) / 6.0;
  }
  for (const auto& [key, count] : edges) {
    r.boundary_edges += count == 1;
    r.non_manifold_edges += count > 2;
  }
  std::vector<char> used(w.positions.size(), 0);
  for (const auto& t : w.triangles) used[t[0]] = used[t[1]] = used[t[2]] = 1;
  for (std::uint32_t v = 0; v < parent.size(); ++v) r.components += used[v] && find(parent, v) == v;
  r.euler = static_cast<long>(r.vertices) - static_cast<long>(edges.size()) + static_cast<long>(r.faces);

  // A vertex is manifold when the far edges of its faces chain into a single cycle (one fan).
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> rings(w.positions.size());
  for (const auto& t : w.triangles) {
    for (int k = 0; k < 3; ++k) rings[t[k]].emplace_back(t[(k + 1) % 3], t[(k + 2) % 3]);
  }
  for (auto& ring : rings) {
    if (ring.empty()) continue;
    std::unordered_map<std::uint32_t, std::uint32_t> next;
    for (const auto& [a, b] : ring) next[a] = b;
    std::uint32_t at = ring.front().first;
    std::size_t steps = 0;
    while (steps <= ring.size()) {
      auto it = next.find(at);
      if (it == next.end()) break;
      at = it->second;
      ++steps;
      if (at == ring.front().first) break;
    }
    r.non_manifold_vertices += steps != ring.size() || at != ring.front().first;
  }

  if (self_intersection) {
    using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;  // exact predicates: no false alarms on slivers
    CGAL::Surface_mesh<Kernel::Point_3> surface;
    std::vector<CGAL::Surface_mesh<Kernel::Point_3>::Vertex_index> vertex(w.positions.size());
    for (std::size_t i = 0; i < w.positions.size(); ++i) {
      vertex[i] = surface.add_vertex(Kernel::Point_3(w.positions[i].x, w.positions[i].y, w.positions[i].z));
    }
    bool built = true;
    for (const auto& t : w.triangles) {
      if (surface.add_face(vertex[t[0]], vertex[t[1]], vertex[t[2]]) == CGAL::Surface_mesh<Kernel::Point_3>::null_face()) {
        built = false;
      }
    }
    r.self_intersects = !built || CGAL::Polygon_mesh_processing::does_self_intersect<CGAL::Parallel_if_available_tag>(surface);
  }
  return r;
}

}  // namespace scatree::meshing
