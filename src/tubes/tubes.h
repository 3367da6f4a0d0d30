// Skeleton -> level set: each segment a tapered round cone (the spheres at its two nodes and the
// cone tangent to both), its exact signed distance written into a narrow band, the union taken
// by minimum. Consecutive segments share their joint sphere, so the surface has no gaps.
// OpenVDB 10 has no LevelSetTubes.h (it arrived in 12.1), hence this voxelizer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "io/mesh.h"
#include "skeleton/skeleton.h"
#include "volume/level_set.h"

namespace scatree::tubes {

struct TubeSettings {
  volume::GridSpec grid;        // voxel_size <= 0: automatic, the thinnest radius / 1.6
  // World units; > 0 blends the segments that meet at a branching node (parent and children, and
  // the children with each other) by a smooth minimum, a collar instead of a crease. Segments along
  // an unbranched run are never blended, so joints there stay exact.
  double fillet = 0.0;
  double min_twig_voxels = 0.75;  // no radius below this many voxels, so no twig vanishes
};

struct TubeReport {
  std::size_t segments = 0;
  std::size_t clamped_nodes = 0;  // radii raised to the min_twig_voxels floor
  double voxel_size = 0.0;
  double voxel_bound = 0.0;  // the budget's upper bound of the active voxels (never below them)
};

// Throws RuntimeError for an empty skeleton, a non-finite position, a radius <= 0 (naming the
// node), or a grid over the voxel budget (before allocating).
volume::LevelSet skeleton_to_level_set(const skeleton::Skeleton& skeleton, const TubeSettings& settings,
                                       TubeReport* report = nullptr);

// The exact signed distance to the round cone of spheres (a, ra) and (b, rb).
double round_cone_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, double ra, double rb);

}  // namespace scatree::tubes

namespace scatree::tubes {

// Bark texture coordinates: for each vertex, its nearest segment gives v, the distance along the
// branch from its root, and u, the angle around the segment (from a frame carried down the tree
// without twist) times the branch radius there; both divided by `tile` (world units), so texels
// stay square. u jumps where the angle wraps: a per-vertex layout has one seam per branch.
void bark_uvs(const skeleton::Skeleton& skeleton, io::Mesh& mesh, double tile);

// Per bark vertex, the skeleton's values at the same nearest segment bark_uvs finds: the
// segment's depth (segments from its root) and tree, and the distance from the root and the radius
// interpolated along it. Zero for a vertex no segment is near. Pipelines drive shading and wind
// from these (rop_usd writes them as primvars).
struct BarkAttributes {
  std::vector<std::int32_t> branch_depth, tree_id;
  std::vector<float> distance_from_root, radius;
};
BarkAttributes bark_attributes(const skeleton::Skeleton& skeleton, const io::Mesh& mesh);

// Per mesh vertex, the segment bark_uvs and bark_attributes take for it: the one nearest by signed
// distance to its tapered surface among the segments listed in the vertex's cell of a grid a
// median segment long (each segment is listed in every cell its box, grown by 1.5 radii and half a
// cell, overlaps). `node` is the segment's child node (-1 when no segment is that near) and `t`
// where along it, 0 at the parent and 1 at `node`.
struct NearestSegments {
  std::vector<std::int32_t> node;
  std::vector<double> t;
};
NearestSegments nearest_segments(const skeleton::Skeleton& skeleton, const io::Mesh& mesh);

}  // namespace scatree::tubes
