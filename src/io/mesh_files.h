// Mesh files. Reading: OBJ, PLY (ASCII or binary), STL (ASCII or binary) and OFF (text); OBJ and
// STL with CGAL's stream support, PLY and OFF by hand (io/ply_reader.h says why). Writing: OBJ,
// binary PLY, binary STL, OFF and USDA (USD's text form, written by hand since Debian has no USD
// library), with normals where the format holds them. The format comes from the file extension.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/mesh.h"

namespace scatree::io {

enum class MeshFormat { kObj, kPly, kStl, kOff };

// The format for a path's extension (case-insensitive), or nothing for an unknown extension.
std::optional<MeshFormat> mesh_format_for(const std::filesystem::path& path);
// "OBJ, PLY, STL or OFF (.obj .ply .stl .off)", for error messages.
std::string mesh_formats_text();

// Reads and validates a mesh. Polygons with more than three corners are split into fans.
// Throws RuntimeError (or MeshError) naming the file and what is wrong, also for a file larger
// than kMaxInputFileBytes (io/input.h) or a header whose counts the file cannot hold.
Mesh read_mesh_file(const std::filesystem::path& path);
// The same for a file's bytes in memory; `name` (the file's path) starts every error message.
Mesh read_mesh_bytes(std::string_view bytes, MeshFormat format, const std::string& name);

// The extensions write_mesh_file takes, lower case with the dot.
const std::vector<std::string>& writable_mesh_extensions();

// Writes through a temporary file that is renamed into place. Numbers keep nine significant
// digits, so every float comes back exactly.
void write_mesh_file(const Mesh& mesh, const std::filesystem::path& path);

}  // namespace scatree::io
