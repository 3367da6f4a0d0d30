// Mesh -> narrow-band level set that stays a sane solid for real-world meshes: holes, open
// borders, flipped or self-intersecting triangles, overlapping parts.
#pragma once

#include <cstdint>

#include "io/mesh.h"
#include "volume/level_set.h"

namespace scatree::volume {

struct MeshToVolumeSettings {
  GridSpec grid;
  bool shell = false;      // a shell of `thickness` around the surface instead of the solid
  double thickness = 0.1;  // world units, shell only
};

struct MeshToVolumeReport {
  std::uint64_t classified_voxels = 0;  // voxels whose inside/outside was voted on
  std::uint64_t ambiguous_voxels = 0;   // voxels whose six votes did not agree
};

// Solid: the distance to the mesh (OpenVDB's unsigned distance field) signed by a winding-number
// vote (see winding_vote.h); where holes leave the inside unbounded by triangles, the band follows
// the vote's boundary, capping the hole. Shell: the unsigned distance minus half the thickness.
// Throws RuntimeError before allocating when the grid would exceed the voxel budget.
LevelSet mesh_to_level_set(const io::Mesh& mesh, const MeshToVolumeSettings& settings,
                           MeshToVolumeReport* report = nullptr);

}  // namespace scatree::volume
