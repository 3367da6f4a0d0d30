// A level set's surface meshed tile by tile (convert_vdb), so that memory is bounded by a tile's
// work and the result, never by the whole mesh at full resolution and its working copies.
#pragma once

#include <memory>

#include <cstddef>

#include "io/mesh.h"
#include "volume/level_set.h"
#include "volume/level_set_to_mesh.h"

namespace scatree::meshing {

struct TiledMeshing {
  volume::MeshingSettings meshing;  // isovalue, adaptivity, relaxation
  int tile_voxels = 256;            // a tile's side, a multiple of 8
  bool cleanup = true;              // clean_up's two steps (meshing/cleanup.h)
  std::size_t min_piece_faces = 16;
  double min_piece_volume = 1.0;    // voxels cubed: closed pieces enclosing less go too (drop_small_pieces)
  std::size_t max_faces = 0;        // a face budget; 0 for none
  // A surface of up to this many faces before decimation (two a crossed voxel edge, counted
  // beforehand) is stitched whole and then decimated at once, which is faster and has no seams to
  // keep; a larger one (a hero tree) decimates each tile to its share before the next, so that
  // memory stays bounded. 0: always per tile.
  std::size_t whole_decimation_faces = 8'000'000;
};

struct TiledMeshReport {
  std::size_t tiles = 0;                   // that held any surface
  std::size_t faces_before_decimation = 0;
  std::size_t tiles_left_whole = 0;        // whose decimation would have moved a vertex another tile shares
  std::size_t removed_pieces = 0;
  std::size_t separated_vertices = 0;
};

// The same surface as volume::level_set_to_mesh, clean_up and decimate in a row, made a tile at a
// time:
// - Each tile meshes the polygons whose centroid lies in its cube and a margin around them
//   (volume::mesh_tile), relaxes them on the surface and parts coincident vertices; the margin is
//   wide enough that the tile's own polygons come out as they would for the whole grid.
// - Its own polygons are then, for a surface over whole_decimation_faces, decimated to the tile's
//   share of the budget (its share of the surface), their border (the seams with the next tiles)
//   kept exactly, and given normals.
// - The tiles are stitched in order: a vertex on a seam is identified by the position volumeToMesh
//   gave it, which every tile computes bit for bit alike, so the seams close exactly.
// - Stray pieces are dropped over the whole result; a surface of up to whole_decimation_faces is
//   decimated last, as one mesh, and given normals then.
// Tiles are meshed in parallel and stitched in order, so the result is the same at any thread
// count. Throws RuntimeError when there is no surface.
//
// A surface of up to whole_decimation_faces goes through one MeshedSurface: stitched and cleaned,
// without normals, before decimation. A caller meshing one level set twice with the same settings
// but for max_faces (a full mesh and a decimated one) passes the first call's surface to the
// second (`reuse`), which then skips the meshing; `meshed`, when given, receives it.
struct MeshedSurface {
  io::Mesh mesh;
  TiledMeshReport report;
};
io::Mesh mesh_level_set(const volume::LevelSet& level_set, const TiledMeshing& settings, TiledMeshReport* report = nullptr,
                        const MeshedSurface* reuse = nullptr, std::shared_ptr<const MeshedSurface>* meshed = nullptr);

}  // namespace scatree::meshing
