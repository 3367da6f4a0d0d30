// Inside or outside, for meshes that are not watertight: every voxel row along X, Y and Z is one
// ray through the mesh (Embree), and the winding number accumulated from each end of the row
// votes. A closed, consistently oriented mesh gets six agreeing votes everywhere; a hole spoils
// only the rows through it, and only from one end, so the majority still decides. Winding
// numbers rather than parity keep overlapping parts (winding 2) and inward-facing meshes
// (winding -1) solid. Large holes can spoil most rows through a voxel, so where the votes
// disagree the generalized winding number decides (winding.h).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "io/mesh.h"

namespace scatree::volume {

// A box of voxels in index space; voxel (i, j, k) is centred at (i, j, k) * voxel_size.
struct VoxelBox {
  std::array<std::int64_t, 3> origin{};
  std::array<std::int64_t, 3> size{};
  std::uint64_t count() const { return static_cast<std::uint64_t>(size[0] * size[1] * size[2]); }
  std::uint64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::uint64_t>(((k - origin[2]) * size[1] + (j - origin[1])) * size[0] + (i - origin[0]));
  }
};

struct InsideVotes {
  VoxelBox box;
  std::vector<std::uint8_t> votes;  // 0..6 "inside" votes per voxel, X fastest
  static constexpr int kVoters = 6;
  bool inside(std::uint64_t index) const { return votes[index] * 2 >= kVoters; }  // ties count as inside
  // Two to four votes of six: no clear majority. A hole spoils the rows through it from one end
  // only, so a single hole in a voxel's six rows leaves five agreeing; it takes holes in two
  // rows to split a vote.
  static bool disputed(std::uint8_t vote) { return vote >= 2 && vote <= kVoters - 2; }
};

InsideVotes vote_inside(const io::Mesh& mesh, double voxel_size, const VoxelBox& box);

// The voxels whose vote is disputed (InsideVotes::disputed).
std::uint64_t count_ambiguous(const InsideVotes& votes);

}  // namespace scatree::volume
