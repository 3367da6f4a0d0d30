// The translation unit that includes CGAL's point-set IO.
#include "io/point_files.h"

#include <CGAL/Point_set_3.h>
#include <CGAL/Point_set_3/IO/PLY.h>
#include <CGAL/Point_set_3/IO/XYZ.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using PointSet = CGAL::Point_set_3<Kernel::Point_3>;

// A float attribute stored in the file as any numeric PLY type.
template <class Out>
bool read_attribute(const PointSet& set, const std::string& name, std::vector<Out>& out) {
  auto try_type = [&](auto tag) {
    using T = decltype(tag);
    auto [map, found] = set.template property_map<T>(name);
    if (!found) return false;
    out.clear();
    for (auto index : set) out.push_back(static_cast<Out>(map[index]));
    return true;
  };
  return try_type(float()) || try_type(double()) || try_type(std::int32_t()) || try_type(std::uint32_t()) ||
         try_type(std::int16_t()) || try_type(std::uint16_t()) || try_type(std::int8_t()) || try_type(std::uint8_t());
}

}  // namespace

PointCloud read_point_file(const fs::path& path, const PointAttributes& defaults) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw RuntimeError(path.string() + ": no such file");
  PointSet set;
  bool ok = false;
  if (extension == ".ply") {
    std::ifstream in(path, std::ios::binary);
    ok = CGAL::IO::read_PLY(in, set);
  } else if (extension == ".xyz" || extension == ".txt") {
    std::ifstream in(path);
    ok = CGAL::IO::read_XYZ(in, set);
  } else {
    throw RuntimeError(path.string() + ": unknown point format '" + extension + "', expected .ply, .xyz or .txt");
  }
  if (!ok) throw RuntimeError(path.string() + ": not a readable point file");
  if (set.size() == 0) throw RuntimeError(path.string() + ": the file has no points");

  PointCloud points;
  const std::size_t n = set.size();
  points.positions.reserve(n);
  for (auto index : set) {
    const auto& p = set.point(index);
    points.positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
  auto fill = [&](const char* name, std::vector<float>& values, float fallback) {
    if (!read_attribute(set, name, values)) values.assign(n, fallback);
  };
  fill("influence_radius", points.influence_radius, defaults.influence_radius);
  fill("kill_distance", points.kill_distance, defaults.kill_distance);
  fill("weight", points.weight, defaults.weight);
  fill("leaf_chance", points.leaf_chance, defaults.leaf_chance);
  if (!read_attribute(set, kPointCloudAttribute, points.cloud)) points.cloud.assign(n, defaults.cloud);
  try {
    points.validate();
  } catch (const RuntimeError& e) {
    throw RuntimeError(path.string() + ": " + e.what());
  }
  return points;
}

void write_point_ply(const PointCloud& points, const fs::path& path) {
  PointSet set;
  set.reserve(points.size());
  std::vector<PointSet::Property_map<float>> maps;
  for (const char* name : kPointFloatAttributes) maps.push_back(set.add_property_map<float>(name, 0.0f).first);
  auto cloud = set.add_property_map<std::int32_t>(kPointCloudAttribute, 0).first;
  const std::vector<float>* columns[] = {&points.influence_radius, &points.kill_distance, &points.weight,
                                         &points.leaf_chance};
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3f& p = points.positions[i];
    auto index = set.insert(Kernel::Point_3(p.x, p.y, p.z));
    for (std::size_t a = 0; a < maps.size(); ++a) maps[a][*index] = (*columns[a])[i];
    cloud[*index] = points.cloud[i];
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
