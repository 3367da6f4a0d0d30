// Point files: PLY (a vertex element, with any per-point attributes of scatree's names) and XYZ
// text. Read by hand (io/ply_reader.h says why), written with CGAL's Point_set_3 support.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "io/points.h"

namespace scatree::io {

enum class PointFormat { kPly, kXyz };

// The format for a path's extension (.ply; .xyz or .txt), or nothing for an unknown extension.
std::optional<PointFormat> point_format_for(const std::filesystem::path& path);

// Reads .ply (binary or ASCII) or .xyz/.txt ("x y z" per line, or "x y z nx ny nz" with the
// normals ignored, '#' comments, an optional point count on the first line). Throws RuntimeError
// naming the file for unreadable, empty, non-finite or too large input (kMaxInputFileBytes).
// `defaults` fill in the attributes the file lacks.
PointCloud read_point_file(const std::filesystem::path& path, const PointAttributes& defaults);
// The same for a file's bytes in memory; `name` (the file's path) starts every error message.
PointCloud read_point_bytes(std::string_view bytes, PointFormat format, const std::string& name,
                            const PointAttributes& defaults);

// Writes binary PLY: x y z and every attribute, through a temporary file renamed into place.
void write_point_ply(const PointCloud& points, const std::filesystem::path& path);

}  // namespace scatree::io
