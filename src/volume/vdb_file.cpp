#include "volume/vdb_file.h"

#include <openvdb/io/File.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/tools/LevelSetUtil.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "volume/level_set_grid.h"

namespace fs = std::filesystem;

namespace scatree::volume {
namespace {

template <class T>
void add_attribute(openvdb::points::PointDataGrid& grid, const openvdb::tools::PointIndexGrid& index,
                   const std::string& name, const std::vector<T>& values) {
  openvdb::points::appendAttribute<T>(grid.tree(), name);
  openvdb::points::PointAttributeVector<T> wrapper(values);
  openvdb::points::populateAttribute<openvdb::points::PointDataTree, openvdb::tools::PointIndexTree,
                                     openvdb::points::PointAttributeVector<T>>(grid.tree(), index.tree(), name, wrapper);
}

openvdb::points::PointDataGrid::Ptr point_grid(const NamedPoints& named) {
  const io::PointCloud& cloud = *named.points;
  std::vector<openvdb::Vec3R> positions(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    positions[i] = openvdb::Vec3R(cloud.positions[i].x, cloud.positions[i].y, cloud.positions[i].z);
  }
  openvdb::points::PointAttributeVector<openvdb::Vec3R> wrapper(positions);
  const float voxel_size = cloud.size() > 1 ? openvdb::points::computeVoxelSize(wrapper, 8) : 1.0f;
  auto transform = openvdb::math::Transform::createLinearTransform(voxel_size);
  auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(wrapper, *transform);
  auto grid = openvdb::points::createPointDataGrid<openvdb::points::NullCodec, openvdb::points::PointDataGrid>(
      *index, wrapper, *transform);
  add_attribute(*grid, *index, "influence_radius", cloud.influence_radius);
  add_attribute(*grid, *index, "kill_distance", cloud.kill_distance);
  add_attribute(*grid, *index, "weight", cloud.weight);
  add_attribute(*grid, *index, "leaf_chance", cloud.leaf_chance);
  add_attribute(*grid, *index, io::kPointCloudAttribute, cloud.cloud);
  if (cloud.has_targets()) {  // as in point PLY files: absent, every point targets every node
    add_attribute(*grid, *index, io::kPointTargetAttributes[0], cloud.target_tree);
    add_attribute(*grid, *index, io::kPointTargetAttributes[1], cloud.target_order_min);
    add_attribute(*grid, *index, io::kPointTargetAttributes[2], cloud.target_order_max);
  }
  grid->setName(named.name);
  return grid;
}

// The header holds the UUID as 36 ASCII characters right after the magic number, the file
// version, the library version and the grid-offsets flag.
constexpr std::size_t kUuidOffset = 8 + 4 + 4 + 4 + 1;
constexpr std::size_t kUuidLength = 36;

}  // namespace

void write_vdb_file(const fs::path& path, const std::vector<NamedLevelSet>& level_sets,
                    const std::vector<NamedPoints>& points) {
  ensure_openvdb();
  openvdb::GridPtrVec grids;
  for (const NamedLevelSet& named : level_sets) {
    openvdb::FloatGrid::Ptr grid = grid_of(named.level_set)->deepCopy();
    if (named.fog) openvdb::tools::sdfToFogVolume(*grid);
    grid->setName(named.name);
    grids.push_back(grid);
  }
  for (const NamedPoints& named : points) grids.push_back(point_grid(named));

  AtomicFile file(path);
  {
    openvdb::io::File out(file.temporary_path().string());
    out.write(grids);
    out.close();
  }
  std::fstream patch(file.temporary_path(), std::ios::in | std::ios::out | std::ios::binary);
  std::ostringstream content;
  content << patch.rdbuf();
  std::string bytes = content.str();
  if (bytes.size() < kUuidOffset + kUuidLength || bytes[kUuidOffset + 8] != '-') {
    throw RuntimeError(path.string() + ": unexpected .vdb header layout");
  }
  std::fill(bytes.begin() + kUuidOffset, bytes.begin() + kUuidOffset + kUuidLength, '0');
  const std::string hex = hash_bytes(bytes).hex();
  char uuid[kUuidLength + 1];
  std::snprintf(uuid, sizeof(uuid), "%.8s-%.4s-%.4s-%.4s-%.12s", hex.c_str(), hex.c_str() + 8, hex.c_str() + 12,
                hex.c_str() + 16, hex.c_str() + 20);
  patch.clear();
  patch.seekp(static_cast<std::streamoff>(kUuidOffset));
  patch.write(uuid, kUuidLength);
  patch.close();
  if (!patch) throw RuntimeError("cannot write " + path.string());
  file.commit();
}

}  // namespace scatree::volume
