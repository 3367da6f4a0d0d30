// Skeleton files: binary PLY (a vertex element x y z radius parent depth tree, an edge element,
// and a leaf element) and OBJ polylines, one per unbranched run.
#pragma once

#include <filesystem>

#include "skeleton/skeleton.h"

namespace scatree::io {

// The format follows the extension (.ply or .obj); written through a temporary file.
void write_skeleton_file(const skeleton::Skeleton& skeleton, const std::filesystem::path& path);

}  // namespace scatree::io
