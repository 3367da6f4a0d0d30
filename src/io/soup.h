// Meshes as polygon soups (a point list and index lists), the form CGAL's IO and repair take.
#pragma once

#include <cstddef>
#include <vector>

#include "io/mesh.h"

namespace scatree::io {

using Polygon = std::vector<std::size_t>;

template <class Point>
void mesh_to_soup(const Mesh& mesh, std::vector<Point>& points, std::vector<Polygon>& polygons) {
  points.clear();
  points.reserve(mesh.positions.size());
  for (const Vec3f& p : mesh.positions) points.emplace_back(p.x, p.y, p.z);
  polygons.clear();
  polygons.reserve(mesh.triangles.size());
  for (const Triangle& t : mesh.triangles) polygons.push_back({t[0], t[1], t[2]});
}

// A polygon of n >= 3 corners as n - 2 triangles fanned from its first corner.
inline void append_fan(const Polygon& polygon, std::vector<Triangle>& triangles) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
    triangles.push_back({static_cast<std::uint32_t>(polygon[0]), static_cast<std::uint32_t>(polygon[k]),
                         static_cast<std::uint32_t>(polygon[k + 1])});
  }
}

template <class Point>
void append_points(const std::vector<Point>& points, std::vector<Vec3f>& positions) {
  positions.reserve(positions.size() + points.size());
  for (const Point& p : points) {
    positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
}

}  // namespace scatree::io
