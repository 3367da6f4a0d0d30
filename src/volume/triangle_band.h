// Internal to src/volume: the exact distance from voxel centres to a triangle mesh, in a narrow
// band around it.
#pragma once

#include <openvdb/openvdb.h>

#include "io/mesh.h"

namespace scatree::volume {

// The unsigned distance, in voxels, from every voxel centre (i, j, k) * voxel_size that lies
// closer than `band` voxels to a triangle of `mesh`, to the nearest triangle. Those voxels are
// active and hold the distance; every other value is the background, `band`. The grid has the
// identity transform (distances and coordinates in voxels).
//
// Each voxel's value is the minimum over the triangles whose box, grown by the band, holds it, of
// an exact point-triangle distance in float: so it does not depend on the order of the triangles
// or on the number of threads. Work grows with triangles x (triangle size + 2 band)^3, which is
// the right trade for the solid's thin band (3 voxels) and small triangles; OpenVDB's
// meshToUnsignedDistanceField, which floods outward from each triangle, is the one for wide
// bands.
openvdb::FloatGrid::Ptr triangle_band_distance(const io::Mesh& mesh, double voxel_size, float band);

}  // namespace scatree::volume
