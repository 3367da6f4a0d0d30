// Clean-up of real-world triangle soups before voxelizing: merge duplicate vertices, drop
// degenerate and duplicate faces, make orientation consistent, and turn every connected part so
// that it encloses positive volume (CGAL Polygon Mesh Processing).
#pragma once

#include <cstddef>

#include "io/mesh.h"

namespace scatree::meshing {

struct SoupRepairReport {
  std::size_t faces_before = 0;
  std::size_t faces_after = 0;
  std::size_t components = 0;
  std::size_t flipped_components = 0;  // parts turned inside out, now outward
};

io::Mesh repair_soup(const io::Mesh& mesh, SoupRepairReport* report = nullptr);

}  // namespace scatree::meshing
