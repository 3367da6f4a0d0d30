// Level set -> triangle mesh (OpenVDB's volumeToMesh), wound counter-clockwise seen from outside,
// with normals from the distance field's gradient.
#pragma once

#include "io/mesh.h"
#include "volume/level_set.h"

namespace scatree::volume {

struct MeshingSettings {
  double isovalue = 0.0;    // world units: the surface meshed is distance == isovalue
  double adaptivity = 0.0;  // 0 keeps every voxel's face; up to 1 merges flat areas into larger faces
  int relax = 0;            // iterations of relax_on_surface
};

// Quads are split along their shorter diagonal. Throws RuntimeError for an empty result.
io::Mesh level_set_to_mesh(const LevelSet& level_set, const MeshingSettings& settings);

// Evens out the mesh without leaving the surface: each iteration moves every vertex half way to
// the centroid of its neighbours, then back onto the isosurface by Newton steps along the
// gradient. volumeToMesh's vertices are averaged edge crossings, irregular on thin tubes; relaxed,
// the faces turn less sharply from one to the next and stay as close to the surface.
void relax_on_surface(const LevelSet& level_set, io::Mesh& mesh, int iterations, double isovalue);

// Sets the mesh's normals to the level set's unit gradient at each vertex.
void set_normals_from_gradient(const LevelSet& level_set, io::Mesh& mesh);

}  // namespace scatree::volume
