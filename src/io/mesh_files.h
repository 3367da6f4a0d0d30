// Mesh files: OBJ, PLY (ASCII or binary), STL (ASCII or binary) and OFF, read and written with
// CGAL's stream support. The format comes from the file extension.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "io/mesh.h"

namespace scatree::io {

enum class MeshFormat { kObj, kPly, kStl, kOff };

// The format for a path's extension (case-insensitive), or nothing for an unknown extension.
std::optional<MeshFormat> mesh_format_for(const std::filesystem::path& path);
// "OBJ, PLY, STL or OFF (.obj .ply .stl .off)", for error messages.
std::string mesh_formats_text();

// Reads and validates a mesh. Polygons with more than three corners are split into fans.
// Throws RuntimeError (or MeshError) naming the file and what is wrong.
Mesh read_mesh_file(const std::filesystem::path& path);

// Writes through a temporary file that is renamed into place. PLY and STL are binary.
void write_mesh_file(const Mesh& mesh, const std::filesystem::path& path);

}  // namespace scatree::io
