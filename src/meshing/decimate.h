// Decimation to a face budget, keeping a closed 2-manifold mesh closed and manifold.
#pragma once

#include <cstddef>
#include <vector>

#include "io/mesh.h"

namespace scatree::meshing {

// Removes faces by edge collapse (meshoptimizer's quadric simplifier; vertices keep their
// positions) until at most `max_faces` faces remain. Vertices are welded by exact position first,
// as check_mesh sees them. Boundary edges are kept exactly as they are, and so is the ring of faces
// around any spot that is not manifold in the input (an edge in three faces or more, a vertex
// whose faces form more than one fan): wherever the input is a 2-manifold, the result is one too,
// with the same pieces and genus. The mesh is decimated in chunks on every core; collapses that
// would pinch the surface are found afterwards and their chunk redone with the faces around them
// kept, and a chunk that still tears is halved, down to a few dozen faces kept as they are. A
// budget the mesh cannot reach without tearing gives the smallest mesh found, with a warning.
// Progress is shown for long runs. Normals, UVs and colours are dropped when faces are removed:
// the caller recomputes them. A mesh already within the budget comes back unchanged, less its
// normals.
struct DecimateOptions {
  // No progress bar and no warning, for a caller that decimates many pieces and reports for them
  // all (meshing/tiled_mesh.h).
  bool quiet = false;
  // One flag a vertex: the faces round the flagged vertices are kept as they are. No new edge then
  // reaches them, so a piece that meets other pieces at those vertices can be decimated apart from
  // them and still fit them.
  const std::vector<char>* keep_around = nullptr;
};
io::Mesh decimate(const io::Mesh& mesh, std::size_t max_faces, const DecimateOptions& options = {});

// The reference decimation: CGAL's edge collapse with Lindstrom-Turk cost and placement (vertices
// move to minimise the change in volume and shape), refusing collapses that flip a face. About 20
// times slower than decimate(); the tests and the benchmark measure decimate() against it. Stops at `max_faces` faces or one less (a collapse removes two).
// Normals, UVs and colours are dropped as above. Throws RuntimeError for a mesh that is not a
// 2-manifold by index (its faces cannot all be added to a halfedge mesh).
io::Mesh decimate_edge_collapse(const io::Mesh& mesh, std::size_t max_faces);

}  // namespace scatree::meshing
