// What decoded data must hold for the code downstream, which indexes by it without checking: a
// reader that accepts data breaking these has let a forged file through. Each check aborts, so
// libFuzzer reports the input.
#pragma once

#include <cstdio>
#include <cstdlib>

#include "io/mesh.h"
#include "skeleton/skeleton.h"

namespace scatree::fuzz {

[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "the reader accepted %s\n", what);
  std::abort();
}

inline void check_mesh(const io::Mesh& mesh) {
  const std::size_t n = mesh.positions.size();
  for (const io::Triangle& triangle : mesh.triangles) {
    for (std::uint32_t index : triangle) {
      if (index >= n) broken("a mesh whose triangle refers to a missing vertex");
    }
  }
  if ((!mesh.normals.empty() && mesh.normals.size() != n) || (!mesh.uvs.empty() && mesh.uvs.size() != n) ||
      (!mesh.colors.empty() && mesh.colors.size() != n)) {
    broken("a mesh whose normals, uvs or colours do not match its vertices");
  }
}

// pipe_radii indexes an array of max(trees, 1) by each node's `tree`. (Parents need no check
// here: validate() keeps them below the node, and every user treats any negative one as a root.)
inline void check_skeleton(const skeleton::Skeleton& skeleton) {
  const std::int32_t trees = skeleton.trees > 1 ? skeleton.trees : 1;
  for (std::size_t i = 0; i < skeleton.size(); ++i) {
    if (skeleton.tree[i] < 0 || skeleton.tree[i] >= trees) broken("a skeleton node of a tree outside [0, max(trees, 1))");
  }
}

}  // namespace scatree::fuzz
