// .vdb files: level sets as named float grids and attraction points as an OpenVDB
// PointDataGrid ("P" plus every per-point attribute), as Houdini reads them.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io/points.h"
#include "volume/level_set.h"

namespace scatree::volume {

struct NamedLevelSet {
  std::string name;
  LevelSet level_set;
  bool fog = false;  // write as a fog volume (0 outside, 1 deep inside) instead of distances
};

struct NamedPoints {
  std::string name;
  const io::PointCloud* points = nullptr;
};

// Writes through a temporary file renamed into place. OpenVDB stamps a random UUID into every
// file; it is replaced by one derived from the content, so the same input gives the same bytes.
void write_vdb_file(const std::filesystem::path& path, const std::vector<NamedLevelSet>& level_sets,
                    const std::vector<NamedPoints>& points);

}  // namespace scatree::volume
