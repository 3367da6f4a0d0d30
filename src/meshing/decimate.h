// Decimation to a face budget by edge collapse (CGAL, Lindstrom-Turk), keeping a
// closed 2-manifold mesh closed and manifold.
#pragma once

#include <cstddef>

#include "io/mesh.h"

namespace scatree::meshing {

// Collapses edges until at most `max_faces` faces remain (about; collapses remove two faces).
// Normals are dropped: the caller recomputes them. Throws RuntimeError for a mesh that is not
// a 2-manifold (its faces cannot all be added to a halfedge mesh).
io::Mesh decimate(const io::Mesh& mesh, std::size_t max_faces);

}  // namespace scatree::meshing
