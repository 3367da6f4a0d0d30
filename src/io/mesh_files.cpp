// Mesh readers: OBJ and STL through CGAL's stream support (the one translation unit that
// includes it), PLY and OFF by hand, because CGAL's readers allocate whatever counts the file's
// header claims.
#include "io/mesh_files.h"

#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/STL.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cctype>
#include <limits>

#include "core/text.h"
#include "io/input.h"
#include "io/ply_reader.h"
#include "io/soup.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;

// CGAL's OBJ reader stops at "nan" or "inf" without saying why; this finds the line, so the
// error can.
std::optional<int> first_non_finite_line(std::string_view text) {
  TextLines lines(text);
  std::string_view line, word;
  while (lines.next(line)) {
    if (!next_word(line, word) || word != "v") continue;
    while (next_word(line, word) && word[0] != '#') {
      std::string lower(word);
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
      if (lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos) return lines.number();
    }
  }
  return std::nullopt;
}

// A soup from CGAL as a triangle mesh, checking what CGAL leaves unchecked.
Mesh mesh_from_soup(const std::vector<Point>& points, const std::vector<Polygon>& polygons, const std::string& name) {
  Mesh mesh;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    if (!fits_float(p.x()) || !fits_float(p.y()) || !fits_float(p.z())) {
      throw MeshError(name + ": vertex " + std::to_string(i) + " has a non-finite or out-of-range coordinate");
    }
  }
  append_points(points, mesh.positions);
  mesh.triangles.reserve(polygons.size());
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const Polygon& polygon = polygons[f];
    if (polygon.size() < 3) {
      throw MeshError(name + ": face " + std::to_string(f) + " has " + std::to_string(polygon.size()) +
                      " corners, expected at least 3");
    }
    for (std::size_t index : polygon) {
      if (index >= points.size()) {
        throw MeshError(name + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(index) +
                        ", but the file has " + std::to_string(points.size()) + " vertices");
      }
    }
    append_fan(polygon, mesh.triangles);
  }
  return mesh;
}

Mesh read_obj(std::string_view bytes, const std::string& name) {
  check_text(bytes, name);
  MemoryStream in(bytes);
  std::vector<Point> points;
  std::vector<Polygon> polygons;
  if (!CGAL::IO::read_OBJ(in, points, polygons, CGAL::parameters::verbose(false))) {
    if (const auto line = first_non_finite_line(bytes)) {
      throw MeshError(name + ":" + std::to_string(*line) + ": a vertex has a non-finite coordinate (NaN or infinity)");
    }
    throw MeshError(name + ": not a readable OBJ file (a malformed line, a non-numeric coordinate, a face index out "
                           "of range, or no faces)");
  }
  return mesh_from_soup(points, polygons, name);
}

Mesh read_stl(std::string_view bytes, const std::string& name) {
  MemoryStream in(bytes);
  std::vector<Point> points;
  std::vector<Polygon> polygons;
  if (!CGAL::IO::read_STL(in, points, polygons, CGAL::parameters::verbose(false))) {
    throw MeshError(name + ": not a readable STL file (neither binary STL nor ASCII 'solid ... endsolid')");
  }
  return mesh_from_soup(points, polygons, name);
}

// Triangles fanned from corner `first` of a polygon, corners added one by one.
class Fan {
 public:
  explicit Fan(std::vector<Triangle>& triangles) : triangles_(triangles) {}
  void add(std::uint32_t corner) {
    if (corners_ >= 2) triangles_.push_back({first_, previous_, corner});
    if (corners_ == 0) first_ = corner;
    previous_ = corner;
    ++corners_;
  }

 private:
  std::vector<Triangle>& triangles_;
  std::uint32_t first_ = 0, previous_ = 0;
  std::uint64_t corners_ = 0;
};

Mesh read_ply(std::string_view bytes, const std::string& name) {
  const PlyFile ply(bytes, name);
  const int v = ply.find("vertex");
  if (v < 0) throw MeshError(name + ": the PLY file has no vertex element");
  const PlyElement& vertex = ply.elements()[static_cast<std::size_t>(v)];
  std::vector<std::vector<int>> keep(ply.elements().size());
  for (const char* axis : {"x", "y", "z"}) {
    const int p = vertex.find(axis);
    if (p < 0 || vertex.properties[static_cast<std::size_t>(p)].is_list) {
      throw MeshError(name + ": the vertex element has no '" + axis + "' coordinate");
    }
    keep[static_cast<std::size_t>(v)].push_back(p);
  }
  int f = ply.find("face");
  if (f < 0) f = ply.find("faces");
  if (f < 0) throw MeshError(name + ": empty mesh: the PLY file has no face element");
  const PlyElement& face = ply.elements()[static_cast<std::size_t>(f)];
  int indices = face.find("vertex_indices");
  if (indices < 0) indices = face.find("vertex_index");
  if (indices < 0 || !face.properties[static_cast<std::size_t>(indices)].is_list) {
    throw MeshError(name + ": the face element has no vertex_indices list");
  }
  keep[static_cast<std::size_t>(f)].push_back(indices);
  if (vertex.count > std::numeric_limits<std::uint32_t>::max()) {
    throw MeshError(name + ": more than 2^32 vertices");
  }
  const auto columns = ply.read(keep);

  Mesh mesh;
  const std::vector<PlyColumn>& xyz = columns[static_cast<std::size_t>(v)];
  mesh.positions.reserve(vertex.count);
  for (std::size_t i = 0; i < vertex.count; ++i) {
    const double x = xyz[0].values[i], y = xyz[1].values[i], z = xyz[2].values[i];
    if (!fits_float(x) || !fits_float(y) || !fits_float(z)) {
      throw MeshError(name + ": vertex " + std::to_string(i) + " has a non-finite or out-of-range coordinate");
    }
    mesh.positions.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  }
  const PlyColumn& lists = columns[static_cast<std::size_t>(f)][0];
  mesh.triangles.reserve(face.count);
  for (std::size_t i = 0; i < face.count; ++i) {
    const std::uint64_t begin = lists.starts[i], end = lists.starts[i + 1];
    if (end - begin < 3) {
      throw MeshError(name + ": face " + std::to_string(i) + " has " + std::to_string(end - begin) +
                      " corners, expected at least 3");
    }
    Fan fan(mesh.triangles);
    for (std::uint64_t k = begin; k < end; ++k) {
      const double index = lists.values[k];
      if (!(index >= 0 && index < static_cast<double>(vertex.count)) || index != static_cast<double>(static_cast<std::uint32_t>(index))) {
        throw MeshError(name + ": face " + std::to_string(i) + " refers to vertex " + format_number(index) +
                        ", but the file has " + std::to_string(vertex.count) + " vertices");
      }
      fan.add(static_cast<std::uint32_t>(index));
    }
  }
  return mesh;
}

// OFF text: a header ("OFF", or with the prefixes ST, C, N and 4 for texture coordinates,
// colours, normals and homogeneous coordinates), the vertex and face counts, one vertex per
// line, then one face per line ("3 0 1 2"); what follows the numbers a line needs is ignored.
Mesh read_off(std::string_view bytes, const std::string& name) {
  check_text(bytes, name);
  TextLines lines(bytes);
  auto fail = [&](const std::string& what) {
    throw MeshError(name + ":" + std::to_string(lines.number()) + ": " + what);
  };
  // The words of the next line that has any, comments left out.
  auto next_line = [&](std::string_view& words) {
    std::string_view line;
    while (lines.next(line)) {
      words = strip_comment(line);
      std::string_view probe = words, word;
      if (next_word(probe, word)) return true;
    }
    return false;
  };
  std::string_view words, word;
  if (!next_line(words) || !next_word(words, word)) throw MeshError(name + ": empty mesh: the file has no OFF header");
  std::string_view prefix = word;
  bool homogeneous = false;
  const std::string_view kOff = "OFF";
  if (prefix.size() < kOff.size() || prefix.substr(prefix.size() - kOff.size()) != kOff) {
    fail("not an OFF file: expected a header such as 'OFF' or 'COFF', got " + quote_word(word));
  }
  prefix.remove_suffix(kOff.size());
  if (prefix.substr(0, 2) == "ST") prefix.remove_prefix(2);
  if (!prefix.empty() && prefix[0] == 'C') prefix.remove_prefix(1);
  if (!prefix.empty() && prefix[0] == 'N') prefix.remove_prefix(1);
  if (!prefix.empty() && prefix[0] == '4') {
    homogeneous = true;
    prefix.remove_prefix(1);
  }
  if (prefix == "n") fail("n-dimensional OFF is not supported");
  if (!prefix.empty()) fail("not an OFF file: unknown header " + quote_word(word));
  std::string_view probe = words;
  const bool counts_follow = next_word(probe, word);
  if (counts_follow && word == "BINARY") fail("binary OFF is not supported; write the mesh as text OFF or PLY");
  if (!counts_follow && !next_line(words)) fail("the header has no vertex and face counts");

  std::string_view vertices_word, faces_word;
  std::uint64_t vertex_count = 0, face_count = 0;
  if (!next_word(words, vertices_word) || !next_word(words, faces_word) || !parse_count(vertices_word, vertex_count) ||
      !parse_count(faces_word, face_count)) {
    fail("expected the vertex, face and edge counts");
  }
  // A vertex line takes at least 6 bytes ("0 0 0\n") and a face line 2: a forged count fails here.
  const std::uint64_t left = lines.bytes_left() + 1;
  if (vertex_count > left / 6 || face_count > left / 2 || vertex_count > std::numeric_limits<std::uint32_t>::max()) {
    fail("the header promises " + std::to_string(vertex_count) + " vertices and " + std::to_string(face_count) +
         " faces, more than the " + std::to_string(lines.bytes_left()) + " bytes after it can hold");
  }

  Mesh mesh;
  mesh.positions.reserve(vertex_count);
  for (std::uint64_t i = 0; i < vertex_count; ++i) {
    if (!next_line(words)) fail("the file ends after " + std::to_string(i) + " of " + std::to_string(vertex_count) + " vertices");
    double p[4] = {0, 0, 0, 1};
    for (int axis = 0; axis < (homogeneous ? 4 : 3); ++axis) {
      if (!next_word(words, word) || !parse_number(word, p[axis])) {
        fail("vertex " + std::to_string(i) + ": expected " + (homogeneous ? "x y z w" : "x y z") + " numbers");
      }
    }
    if (p[3] == 0) fail("vertex " + std::to_string(i) + " has the homogeneous coordinate w = 0");
    for (int axis = 0; axis < 3; ++axis) p[axis] /= p[3];
    if (!fits_float(p[0]) || !fits_float(p[1]) || !fits_float(p[2])) {
      fail("vertex " + std::to_string(i) + " has a non-finite or out-of-range coordinate");
    }
    mesh.positions.emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]));
  }
  mesh.triangles.reserve(face_count);
  for (std::uint64_t f = 0; f < face_count; ++f) {
    if (!next_line(words)) fail("the file ends after " + std::to_string(f) + " of " + std::to_string(face_count) + " faces");
    std::uint64_t corners = 0;
    if (!next_word(words, word) || !parse_count(word, corners)) fail("face " + std::to_string(f) + ": expected its number of corners");
    if (corners < 3) fail("face " + std::to_string(f) + " has " + std::to_string(corners) + " corners, expected at least 3");
    Fan fan(mesh.triangles);
    for (std::uint64_t k = 0; k < corners; ++k) {
      std::uint64_t index = 0;
      if (!next_word(words, word) || !parse_count(word, index)) {
        fail("face " + std::to_string(f) + ": expected " + std::to_string(corners) + " vertex indices");
      }
      if (index >= vertex_count) {
        fail("face " + std::to_string(f) + " refers to vertex " + std::to_string(index) + ", but the file has " +
             std::to_string(vertex_count) + " vertices");
      }
      fan.add(static_cast<std::uint32_t>(index));
    }
  }
  return mesh;
}

}  // namespace

std::optional<MeshFormat> mesh_format_for(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".obj") return MeshFormat::kObj;
  if (extension == ".ply") return MeshFormat::kPly;
  if (extension == ".stl") return MeshFormat::kStl;
  if (extension == ".off") return MeshFormat::kOff;
  return std::nullopt;
}

std::string mesh_formats_text() { return "OBJ, PLY, STL or OFF (.obj .ply .stl .off)"; }

Mesh read_mesh_file(const fs::path& path) {
  const auto format = mesh_format_for(path);
  if (!format) {
    throw RuntimeError(path.string() + ": unknown mesh format '" + path.extension().string() +
                       "', expected " + mesh_formats_text());
  }
  return read_mesh_bytes(read_input_file(path), *format, path.string());
}

Mesh read_mesh_bytes(std::string_view bytes, MeshFormat format, const std::string& name) {
  if (bytes.empty()) throw MeshError(name + ": empty mesh: the file is empty");
  Mesh mesh;
  switch (format) {
    case MeshFormat::kObj: mesh = read_obj(bytes, name); break;
    case MeshFormat::kPly: mesh = read_ply(bytes, name); break;
    case MeshFormat::kStl: mesh = read_stl(bytes, name); break;
    case MeshFormat::kOff: mesh = read_off(bytes, name); break;
  }
  try {
    validate_mesh(mesh);
  } catch (const MeshError& e) {
    throw MeshError(name + ": " + e.what());
  }
  return mesh;
}

}  // namespace scatree::io
