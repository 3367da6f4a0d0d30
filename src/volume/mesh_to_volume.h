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
  // Solid only: voxels whose six ray votes split (2 to 4) are decided by the generalized winding number
  // (Barill et al. 2018); false keeps the votes' majority, as before issue 17.5, for comparison.
  bool winding_number_settles_disputes = true;
};

struct MeshToVolumeReport {
  std::uint64_t classified_voxels = 0;  // voxels whose inside/outside was voted on
  std::uint64_t ambiguous_voxels = 0;   // voxels whose vote was split, 2 to 4 of 6 (the winding number decided them)
};

// Solid: the distance to the mesh (exact, triangle_band.h; OpenVDB's unsigned distance field for
// half widths over 4) signed by a winding-number vote (see winding_vote.h), the voxels it disputes
// settled by the generalized winding number (winding.h); where holes leave the inside unbounded
// by triangles, the band follows the inside's boundary, capping the hole. Shell: OpenVDB's
// unsigned distance minus half the thickness.
// Throws RuntimeError before allocating when the grid would exceed the voxel budget.
LevelSet mesh_to_level_set(const io::Mesh& mesh, const MeshToVolumeSettings& settings,
                           MeshToVolumeReport* report = nullptr);

}  // namespace scatree::volume
