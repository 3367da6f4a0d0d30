// A clean-up pass for meshes out of volumeToMesh, before they go to a pipeline.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "io/mesh.h"

namespace scatree::meshing {

struct CleanupReport {
  std::size_t removed_components = 0;  // stray pieces dropped
  std::size_t removed_faces = 0;
  std::size_t separated_vertices = 0;  // vertices moved off a position another vertex also holds
};

// - Drops connected pieces (by shared vertex) of fewer than `min_component_faces` faces; the
//   largest piece always stays.
// - Where two branches touch inside one voxel, volumeToMesh can emit two vertices (of two sheets
//   that it keeps apart by index) at one position: welded, such a mesh pinches into non-manifold
//   edges and its sheets meet. Each vertex of such a group is moved 1% of the way towards the
//   centroid of its own neighbours, which parts the sheets by far less than a voxel.
CleanupReport clean_up(io::Mesh& mesh, std::size_t min_component_faces);

// Each vertex's piece (faces joined by shared vertices), named by its lowest-numbered vertex.
std::vector<std::uint32_t> pieces_of(const io::Mesh& mesh);

// The two halves of clean_up, for meshes made piece by piece (meshing/tiled_mesh.h).
// drop_small_pieces also drops, when min_volume > 0, closed pieces other than the largest that
// enclose less than min_volume (world units cubed), cavities included: the slivers of air that a
// level set leaves where two branches nearly touch, a fraction of a voxel thick.
void drop_small_pieces(io::Mesh& mesh, std::size_t min_component_faces, CleanupReport& report, double min_volume = 0);
void separate_coincident_vertices(io::Mesh& mesh, CleanupReport& report);

}  // namespace scatree::meshing
