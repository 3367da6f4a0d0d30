// Level set -> triangle mesh (OpenVDB's volumeToMesh), wound counter-clockwise seen from outside,
// with normals from the distance field's gradient.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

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

// Meshing piece by piece, so that a level set's mesh never has to be held, or worked on, at once
// (convert_vdb). The grid's index space is cut into cubes of `tile_voxels` voxels a side (a
// multiple of 8, OpenVDB's leaf); each polygon volumeToMesh makes belongs to the cube that holds
// its centroid in index space.
using TileCoord = std::array<int, 3>;  // a cube's index: its first voxel is tile * tile_voxels

struct SurfaceTile {
  TileCoord tile{};
  std::uint64_t crossing_edges = 0;  // voxel edges in the cube the surface crosses: two faces each at adaptivity 0
};

// The cubes that can own a polygon (those within two voxels of a leaf of the grid), in z, y, x
// order, with how much surface each holds.
std::vector<SurfaceTile> surface_tiles(const LevelSet& level_set, int tile_voxels, double isovalue);

struct TilePatch {
  io::Mesh mesh;                  // triangulated as level_set_to_mesh does, neither relaxed nor with normals
  std::vector<std::uint8_t> owned;  // per triangle: 1 when its polygon's centroid lies in the tile's own cube
};

// The polygons volumeToMesh makes over the whole grid whose centroid lies in the tile's cube grown
// by `margin` voxels, bit for bit as it makes them for the whole grid, from a copy of the grid's
// leaves and tiles around the cube. Vertices are those the polygons use, in volumeToMesh's order.
TilePatch mesh_tile(const LevelSet& level_set, const TileCoord& tile, int tile_voxels, int margin,
                    const MeshingSettings& settings);

// Evens out the mesh without leaving the surface: each iteration moves every vertex half way to
// the centroid of its neighbours, then back onto the isosurface by Newton steps along the
// gradient. volumeToMesh's vertices are averaged edge crossings, irregular on thin tubes; relaxed,
// the faces turn less sharply from one to the next and stay as close to the surface.
void relax_on_surface(const LevelSet& level_set, io::Mesh& mesh, int iterations, double isovalue);

// Sets the mesh's normals to the level set's unit gradient at each vertex.
void set_normals_from_gradient(const LevelSet& level_set, io::Mesh& mesh);

}  // namespace scatree::volume
