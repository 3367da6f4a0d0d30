// Point file readers, and the writer: the translation unit that includes CGAL's point-set IO.
#include "io/point_files.h"

#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO/PLY.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/input.h"
#include "io/ply_reader.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using PointSet = CGAL::Point_set_3<Kernel::Point_3>;

PointCloud read_ply_points(std::string_view bytes, const std::string& name, const PointAttributes& defaults) {
  const PlyFile ply(bytes, name);
  const int v = ply.find("vertex");
  if (v < 0) throw RuntimeError(name + ": the PLY file has no vertex element");
  const PlyElement& vertex = ply.elements()[static_cast<std::size_t>(v)];
  // The columns kept: x y z, then the attributes the file has.
  std::vector<std::vector<int>> keep(ply.elements().size());
  std::vector<int>& kept = keep[static_cast<std::size_t>(v)];
  for (const char* axis : {"x", "y", "z"}) {
    const int p = vertex.find(axis);
    if (p < 0 || vertex.properties[static_cast<std::size_t>(p)].is_list) {
      throw RuntimeError(name + ": the vertex element has no '" + axis + "' coordinate");
    }
    kept.push_back(p);
  }
  // The float attributes, then the integer ones: the cloud and the targets.
  std::vector<const char*> names(std::begin(kPointFloatAttributes), std::end(kPointFloatAttributes));
  names.push_back(kPointCloudAttribute);
  names.insert(names.end(), std::begin(kPointTargetAttributes), std::end(kPointTargetAttributes));
  std::vector<int> column_of;  // per attribute name, its column, or -1 when the file has none
  for (const char* attribute : names) {
    const int p = vertex.find(attribute);
    if (p >= 0 && vertex.properties[static_cast<std::size_t>(p)].is_list) {
      throw RuntimeError(name + ": the vertex property '" + attribute + "' is a list, expected one number per point");
    }
    column_of.push_back(p < 0 ? -1 : static_cast<int>(kept.size()));
    if (p >= 0) kept.push_back(p);
  }
  const auto columns = ply.read(keep);
  const std::vector<PlyColumn>& values = columns[static_cast<std::size_t>(v)];

  PointCloud points;
  const std::size_t n = vertex.count;
  points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = values[0].values[i], y = values[1].values[i], z = values[2].values[i];
    if (!fits_float(x) || !fits_float(y) || !fits_float(z)) {
      throw RuntimeError(name + ": point " + std::to_string(i) + " has a non-finite or out-of-range coordinate");
    }
    constexpr std::size_t kFloats = std::size(kPointFloatAttributes);
    static_assert(kFloats == 4, "the defaults below follow kPointFloatAttributes");
    float attribute[kFloats] = {defaults.influence_radius, defaults.kill_distance, defaults.weight, defaults.leaf_chance};
    for (std::size_t a = 0; a < kFloats; ++a) {
      if (column_of[a] < 0) continue;
      const double value = values[static_cast<std::size_t>(column_of[a])].values[i];
      if (!fits_float(value)) {
        throw RuntimeError(name + ": point " + std::to_string(i) + " has a non-finite or out-of-range " + names[a]);
      }
      attribute[a] = static_cast<float>(value);
    }
    constexpr std::size_t kIntegers = 1 + std::size(kPointTargetAttributes);
    static_assert(kIntegers == 4, "the defaults below follow kPointCloudAttribute and kPointTargetAttributes");
    std::int32_t integer[kIntegers] = {defaults.cloud, defaults.target_tree, defaults.target_order_min,
                                       defaults.target_order_max};
    for (std::size_t a = 0; a < kIntegers; ++a) {
      if (column_of[kFloats + a] < 0) continue;
      const double value = values[static_cast<std::size_t>(column_of[kFloats + a])].values[i];
      if (!(value >= std::numeric_limits<std::int32_t>::min() && value <= std::numeric_limits<std::int32_t>::max()) ||
          value != static_cast<double>(static_cast<std::int32_t>(value))) {
        throw RuntimeError(name + ": point " + std::to_string(i) + " has a " + names[kFloats + a] +
                           " that is not a 32-bit integer");
      }
      integer[a] = static_cast<std::int32_t>(value);
    }
    points.push_back(Vec3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)), attribute[0],
                     attribute[1], attribute[2], attribute[3], integer[0], integer[1], integer[2], integer[3]);
  }
  return points;
}

PointCloud read_xyz_points(std::string_view bytes, const std::string& name, const PointAttributes& defaults) {
  check_text(bytes, name);
  TextLines lines(bytes);
  PointCloud points;
  std::string_view line, word;
  bool first = true;
  while (lines.next(line)) {
    std::string_view words = strip_comment(line);
    double values[7];
    int count = 0;
    std::string_view first_word;
    while (count < 7 && next_word(words, word)) {
      if (count == 0) first_word = word;
      if (!parse_number(word, values[count])) {
        throw RuntimeError(name + ":" + std::to_string(lines.number()) + ": expected a number, got " + quote_word(word));
      }
      ++count;
    }
    if (count == 0) continue;
    // CGAL's XYZ writer may start the file with the number of points.
    std::uint64_t announced = 0;
    const bool is_count = first && count == 1 && parse_count(first_word, announced);
    first = false;
    if (is_count) continue;
    if (count != 3 && count != 6) {
      throw RuntimeError(name + ":" + std::to_string(lines.number()) + ": expected 'x y z' or 'x y z nx ny nz', got " +
                         std::to_string(count) + (count == 7 ? " or more" : "") + " numbers");
    }
    if (!fits_float(values[0]) || !fits_float(values[1]) || !fits_float(values[2])) {
      throw RuntimeError(name + ":" + std::to_string(lines.number()) + ": a non-finite or out-of-range coordinate");
    }
    points.push_back(Vec3f(static_cast<float>(values[0]), static_cast<float>(values[1]), static_cast<float>(values[2])),
                     defaults);
  }
  return points;
}

}  // namespace

std::optional<PointFormat> point_format_for(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".ply") return PointFormat::kPly;
  if (extension == ".xyz" || extension == ".txt") return PointFormat::kXyz;
  return std::nullopt;
}

PointCloud read_point_file(const fs::path& path, const PointAttributes& defaults) {
  const auto format = point_format_for(path);
  if (!format) {
    throw RuntimeError(path.string() + ": unknown point format '" + path.extension().string() +
                       "', expected .ply, .xyz or .txt");
  }
  return read_point_bytes(read_input_file(path), *format, path.string(), defaults);
}

PointCloud read_point_bytes(std::string_view bytes, PointFormat format, const std::string& name,
                            const PointAttributes& defaults) {
  PointCloud points = format == PointFormat::kPly ? read_ply_points(bytes, name, defaults)
                                                  : read_xyz_points(bytes, name, defaults);
  if (points.size() == 0) throw RuntimeError(name + ": the file has no points");
  try {
    points.validate();
  } catch (const RuntimeError& e) {
    throw RuntimeError(name + ": " + e.what());
  }
  return points;
}

void write_point_ply(const PointCloud& points, const fs::path& path) {
  PointSet set;
  set.reserve(points.size());
  std::vector<PointSet::Property_map<float>> maps;
  for (const char* name : kPointFloatAttributes) maps.push_back(set.add_property_map<float>(name, 0.0f).first);
  std::vector<PointSet::Property_map<std::int32_t>> integer_maps{
      set.add_property_map<std::int32_t>(kPointCloudAttribute, 0).first};
  // The targets only where some point has them: a reader takes their absence for "every node".
  if (points.has_targets()) {
    for (const char* name : kPointTargetAttributes) integer_maps.push_back(set.add_property_map<std::int32_t>(name, 0).first);
  }
  const std::vector<float>* columns[] = {&points.influence_radius, &points.kill_distance, &points.weight,
                                         &points.leaf_chance};
  const std::vector<std::int32_t>* integer_columns[] = {&points.cloud, &points.target_tree, &points.target_order_min,
                                                        &points.target_order_max};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3f& p = points.positions[i];
    auto index = set.insert(Kernel::Point_3(p.x, p.y, p.z));
    for (std::size_t a = 0; a < maps.size(); ++a) maps[a][*index] = (*columns[a])[i];
    for (std::size_t a = 0; a < integer_maps.size(); ++a) integer_maps[a][*index] = (*integer_columns[a])[i];
  }
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path(), std::ios::binary);
    CGAL::IO::set_binary_mode(out);
    if (!CGAL::IO::write_PLY(out, set, CGAL::parameters::stream_precision(9))) {
      throw RuntimeError(path.string() + ": cannot write PLY");
    }
    out.close();
    if (!out) throw RuntimeError(path.string() + ": cannot write PLY");
  }
  file.commit();
}

}  // namespace scatree::io
