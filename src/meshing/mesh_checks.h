// What a pipeline asks of a mesh before it takes it: closed, 2-manifold, outward, in one piece
// per body, of the expected genus, and free of self-intersections.
#pragma once

#include <cstddef>

#include "io/mesh.h"

namespace scatree::meshing {

struct MeshReport {
  std::size_t vertices = 0;  // distinct positions
  std::size_t faces = 0;
  std::size_t boundary_edges = 0;        // in one face only
  std::size_t non_manifold_edges = 0;    // in three faces or more
  std::size_t non_manifold_vertices = 0; // whose faces form more than one fan
  std::size_t components = 0;
  long euler = 0;                        // V - E + F
  double volume = 0.0;                   // signed: positive when wound outward
  bool self_intersects = false;          // only checked when asked (CGAL, slow on large meshes)

  bool closed_manifold() const { return boundary_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0; }
  // For a closed manifold: sum over components of genus.
  long genus() const { return (2 * static_cast<long>(components) - euler) / 2; }
};

// Vertices are welded by exact position first, so split seams count as what they are.
MeshReport check_mesh(const io::Mesh& mesh, bool self_intersection);

}  // namespace scatree::meshing
