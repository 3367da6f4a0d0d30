// Skeleton files: binary PLY (a vertex element x y z radius parent depth order tree, an edge element,
// and a leaf element) and OBJ polylines, one per unbranched run. Both are written and read back;
// the readers also take skeletons made elsewhere (Houdini curves, scanned trees): a PLY of
// vertices and edges only, or any OBJ of 'v' and 'l' lines. docs/skeleton_files.md has the details.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "skeleton/skeleton.h"

namespace scatree::io {

// The format follows the extension (.ply or .obj); written through a temporary file.
void write_skeleton_file(const skeleton::Skeleton& skeleton, const std::filesystem::path& path);

enum class SkeletonFormat { kPly, kObj };

// The format for a path's extension (.ply or .obj, case-insensitive), or nothing.
std::optional<SkeletonFormat> skeleton_format_for(const std::filesystem::path& path);

// Where each tree starts when a file gives only segments, not parents (an OBJ, a PLY without a
// `parent` property): at the vertex of its connected component that comes first in the file, or
// at the lowest one (least y; ties to the earlier vertex). A PLY with `parent` names its roots.
enum class SkeletonRoot { kFirstVertex, kLowestVertex };

// The most nodes a skeleton file may hold: parents are 32-bit indices.
inline constexpr std::uint64_t kMaxSkeletonFileNodes = 0x7fffffff;

// Reads a skeleton back from .ply (binary or ASCII; the radius is the vertex property `radius`,
// `pscale` or half of `width`, 0 without one) or .obj (`v x y z [radius]` or `v x y z r g b`, and
// `l` polylines). The nodes are put in the order the Skeleton needs (parents first): the roots,
// in the order of their trees' first vertices in the file, then breadth first, each node's
// children in file order. Depth is recomputed (segments from the root), and so is order (each
// node's first child in that order keeps its branch order, see skeleton.h), tree is the root's rank,
// trunk is 0, born is the depth, iterations the greatest depth; leaves follow their nodes.
// Throws RuntimeError "name: ..." ("name:LINE: ..." for OBJ) for a loop, a segment to a missing
// vertex, a vertex with two parents, a non-finite number, a negative radius, a file without
// segments, counts the file cannot hold, and a file that is not a regular file of at most
// kMaxInputFileBytes (io/input.h).
skeleton::Skeleton read_skeleton_file(const std::filesystem::path& path,
                                      SkeletonRoot root = SkeletonRoot::kFirstVertex);
// The same for a file's bytes in memory; `name` (the file's path) starts every error message.
skeleton::Skeleton read_skeleton_bytes(std::string_view bytes, SkeletonFormat format, const std::string& name,
                                       SkeletonRoot root = SkeletonRoot::kFirstVertex);

}  // namespace scatree::io
