// The one translation unit that includes CGAL's stream support.
#include "io/mesh_files.h"

#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/PLY.h>
#include <CGAL/IO/STL.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <system_error>

#include "io/soup.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;

const char* format_name(MeshFormat format) {
  switch (format) {
    case MeshFormat::kObj: return "OBJ";
    case MeshFormat::kPly: return "PLY";
    case MeshFormat::kStl: return "STL";
    case MeshFormat::kOff: return "OFF";
  }
  return "?";
}

bool read_soup(MeshFormat format, const std::string& path, std::vector<Point>& points,
               std::vector<Polygon>& polygons) {
  switch (format) {
    case MeshFormat::kObj: return CGAL::IO::read_OBJ(path, points, polygons);
    case MeshFormat::kPly: return CGAL::IO::read_PLY(path, points, polygons);
    case MeshFormat::kStl: return CGAL::IO::read_STL(path, points, polygons);
    case MeshFormat::kOff: return CGAL::IO::read_OFF(path, points, polygons);
  }
  return false;
}

// CGAL's text readers stop at "nan" or "inf" without saying why; this finds the line, so the
// error can.
std::optional<int> first_non_finite_line(const fs::path& path, bool obj) {
  std::ifstream in(path);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    std::string word;
    if (obj && !(words >> word && word == "v")) continue;
    while (words >> word) {
      if (word[0] == '#') break;
      std::string lower = word;
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
      if (lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos) return number;
    }
  }
  return std::nullopt;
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
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw RuntimeError(path.string() + ": no such file");

  std::vector<Point> points;
  std::vector<Polygon> polygons;
  if (!read_soup(*format, path.string(), points, polygons)) {
    if (fs::file_size(path, ec) == 0) throw MeshError(path.string() + ": empty mesh: the file is empty");
    if (*format == MeshFormat::kObj || *format == MeshFormat::kOff) {
      if (const auto line = first_non_finite_line(path, *format == MeshFormat::kObj)) {
        throw MeshError(path.string() + ":" + std::to_string(*line) +
                        ": a vertex has a non-finite coordinate (NaN or infinity)");
      }
    }
    throw MeshError(path.string() + ": not a readable " + std::string(format_name(*format)) +
                    " file (a malformed line, a non-numeric coordinate, a face index out of "
                    "range, or no faces)");
  }

  Mesh mesh;
  append_points(points, mesh.positions);
  mesh.triangles.reserve(polygons.size());
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const Polygon& polygon = polygons[f];
    if (polygon.size() < 3) {
      throw MeshError(path.string() + ": face " + std::to_string(f) + " has " +
                      std::to_string(polygon.size()) + " corners, expected at least 3");
    }
    for (std::size_t index : polygon) {
      if (index >= points.size()) {
        throw MeshError(path.string() + ": face " + std::to_string(f) + " refers to vertex " +
                        std::to_string(index) + ", but the file has " +
                        std::to_string(points.size()) + " vertices");
      }
    }
    append_fan(polygon, mesh.triangles);
  }
  try {
    validate_mesh(mesh);
  } catch (const MeshError& e) {
    throw MeshError(path.string() + ": " + e.what());
  }
  return mesh;
}

}  // namespace scatree::io
