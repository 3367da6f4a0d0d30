// Point files: PLY (a vertex element, with any per-point attributes of scatree's names) and XYZ
// text, read and written with CGAL's Point_set_3 support.
#pragma once

#include <filesystem>

#include "io/points.h"

namespace scatree::io {

// Reads .ply (binary or ASCII) or .xyz/.txt ("x y z" per line). Throws RuntimeError naming the
// file for unreadable, empty or non-finite input.
// `defaults` fill in the attributes the file lacks.
PointCloud read_point_file(const std::filesystem::path& path, const PointAttributes& defaults);

// Writes binary PLY: x y z and every attribute, through a temporary file renamed into place.
void write_point_ply(const PointCloud& points, const std::filesystem::path& path);

}  // namespace scatree::io
