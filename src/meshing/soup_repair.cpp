// The translation unit that includes CGAL's Polygon Mesh Processing soup tools.
#include "meshing/soup_repair.h"

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Simple_cartesian.h>

#include <numeric>

namespace scatree::meshing {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Polygon = std::vector<std::size_t>;

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

io::Mesh repair_soup(const io::Mesh& mesh, SoupRepairReport* report) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  std::vector<Point> points;
  points.reserve(mesh.positions.size());
  for (const Vec3f& p : mesh.positions) points.emplace_back(p.x, p.y, p.z);
  std::vector<Polygon> polygons;
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) polygons.push_back({t[0], t[1], t[2]});

  PMP::repair_polygon_soup(points, polygons);
  PMP::orient_polygon_soup(points, polygons);

  io::Mesh out;
  out.positions.reserve(points.size());
  for (const Point& p : points) out.positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  for (const Polygon& polygon : polygons) {
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
      out.triangles.push_back({static_cast<std::uint32_t>(polygon[0]), static_cast<std::uint32_t>(polygon[k]),
                               static_cast<std::uint32_t>(polygon[k + 1])});
    }
  }

  // Parts joined by shared vertices; each part's signed volume says which way it faces.
  std::vector<std::size_t> parent(out.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : out.triangles) {
    parent[find_root(parent, t[1])] = find_root(parent, t[0]);
    parent[find_root(parent, t[2])] = find_root(parent, t[0]);
  }
  std::vector<double> volume(out.positions.size(), 0.0);
  std::vector<char> has_faces(out.positions.size(), 0);
  for (const auto& t : out.triangles) {
    const Vec3d a(out.positions[t[0]]), b(out.positions[t[1]]), c(out.positions[t[2]]);
    const std::size_t root = find_root(parent, t[0]);
    volume[root] += (a ^ (b % c)) / 6.0;
    has_faces[root] = 1;
  }
  std::size_t components = 0, flipped = 0;
  for (std::size_t i = 0; i < parent.size(); ++i) {
    if (find_root(parent, i) == i && has_faces[i]) {
      ++components;
      flipped += volume[i] < 0.0;
    }
  }
  for (auto& t : out.triangles) {
    if (volume[find_root(parent, t[0])] < 0.0) std::swap(t[1], t[2]);
  }
  if (report) {
    report->faces_before = mesh.triangles.size();
    report->faces_after = out.triangles.size();
    report->components = components;
    report->flipped_components = flipped;
  }
  return out;
}

}  // namespace scatree::meshing
