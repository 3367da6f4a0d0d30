// The voxel budget of skeleton_to_level_set: an upper bound of the active voxels its grid will
// hold, in O(nodes) arithmetic before anything is allocated. The proof is in voxel_bound.cpp.
// Internal to scatree_tubes (the tests reach the pieces to check them against brute force).
#pragma once

#include <vector>

#include "core/math.h"
#include "skeleton/skeleton.h"

namespace scatree::tubes {

// The bound, in voxels, for the grid skeleton_to_level_set builds: `radius` the node radii after
// the min_twig_voxels floor (world units), `voxel_size` and `fillet` in world units, `half_width`
// in voxels. Never below the active voxel count; about 1.3x to 1.7x above it on grown trees.
double active_voxel_bound(const skeleton::Skeleton& tree, const std::vector<double>& radius, double voxel_size,
                          int half_width, double fillet);

// The area of the part of the unit sphere where u . c1 >= s1 and u . c2 >= s2 (c1 and c2 unit
// vectors, s1 and s2 in [-1, 1]): the intersection of two spherical caps, in steradians.
double cap_intersection_area(const Vec3d& c1, double s1, const Vec3d& c2, double s2);

// The volume (world units cubed) of the points whose distance to the round cone of spheres (a, ra)
// and (b, rb) lies in (-inner, outer) and whose nearest point on it is on its conical side (neither
// sphere's cap): the cone's side band. 0 for a round cone that is one of its spheres.
double side_band_volume(const Vec3d& a, const Vec3d& b, double ra, double rb, double inner, double outer);

}  // namespace scatree::tubes
