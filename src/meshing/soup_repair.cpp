// The translation unit that includes CGAL's Polygon Mesh Processing soup tools.
#include "meshing/soup_repair.h"

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Simple_cartesian.h>

#include <numeric>

#include "io/soup.h"

namespace scatree::meshing {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using io::Polygon;

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

io::Mesh repair_soup(const io::Mesh& mesh, SoupRepairReport* report) {
  namespace PMP = CGAL::Polygon_mesh_processing;
  std::vector<Point> points;
  std::vector<Polygon> polygons;
  io::mesh_to_soup(mesh, points, polygons);

  PMP::repair_polygon_soup(points, polygons);
  PMP::orient_polygon_soup(points, polygons);

  io::Mesh out;
  io::append_points(points, out.positions);
  for (const Polygon& polygon : polygons) io::append_fan(polygon, out.triangles);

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
