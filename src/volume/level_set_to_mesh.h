// Level set -> triangle mesh (OpenVDB's volumeToMesh), wound counter-clockwise seen from outside,
// with normals from the distance field's gradient.
#pragma once

#include "io/mesh.h"
#include "volume/level_set.h"

namespace scatree::volume {

struct MeshingSettings {
  double isovalue = 0.0;    // world units: the surface meshed is distance == isovalue
  double adaptivity = 0.0;  // 0 keeps every voxel's face; up to 1 merges flat areas into larger faces
};

// Quads are split along their shorter diagonal. Throws RuntimeError for an empty result.
io::Mesh level_set_to_mesh(const LevelSet& level_set, const MeshingSettings& settings);

// Sets the mesh's normals to the level set's unit gradient at each vertex.
void set_normals_from_gradient(const LevelSet& level_set, io::Mesh& mesh);

}  // namespace scatree::volume
