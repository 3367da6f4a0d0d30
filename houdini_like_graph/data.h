// What flows along a graph's wires: a mesh, points, a level set or a skeleton, behind one
// interface that can summarise itself for reports and save itself for the on-disk cache.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/instances.h"
#include "io/mesh.h"
#include "io/points.h"
#include "skeleton/skeleton.h"
#include "volume/level_set.h"

namespace scatree::graph {

// kInstances: prototype meshes placed many times (leaves). Where a port takes a mesh but not
// instances, the instances arrive flattened (InputSpec::delivers, CookContext::input_as).
enum class DataKind { kNone, kMesh, kPoints, kLevelSet, kSkeleton, kInstances };

const char* data_kind_name(DataKind kind);     // "mesh", "points", ...
const char* data_kind_article(DataKind kind);  // "a mesh", "points", ...

class Data {
 public:
  virtual ~Data() = default;
  virtual DataKind kind() const = 0;
  // The `output` object of a report entry.
  virtual nlohmann::json summary() const = 0;
  virtual void save(std::ostream& out) const = 0;
  // The axis-aligned bounds of what it holds, in world units; false when it has none (empty, or
  // not geometry).
  virtual bool bounds(Vec3d& lo, Vec3d& hi) const {
    (void)lo, (void)hi;
    return false;
  }

  // Work derived from this result that another node of the run may reuse. Each kind of work has
  // one slot, holding the newest value under a key that names every setting it depends on; it
  // lives as long as the result does, or until the next value of its kind replaces it. (Two
  // convert_vdb nodes mesh one level set, one of them decimating: the second starts from the
  // first's surface, and a third with other settings holds no more than one surface beside them.)
  std::shared_ptr<const void> derived(const std::string& kind, const std::string& key) const {
    std::lock_guard<std::mutex> lock(derived_mutex_);
    const auto slot = derived_.find(kind);
    return slot != derived_.end() && slot->second.first == key ? slot->second.second : nullptr;
  }
  void keep_derived(const std::string& kind, const std::string& key, std::shared_ptr<const void> value) const {
    std::lock_guard<std::mutex> lock(derived_mutex_);
    derived_[kind] = {key, std::move(value)};
  }

 private:
  mutable std::mutex derived_mutex_;
  mutable std::map<std::string, std::pair<std::string, std::shared_ptr<const void>>> derived_;
};

using DataPtr = std::shared_ptr<const Data>;

// {"min": [x, y, z], "max": [...], "size": [...]} of Data::bounds, or null when it has none.
nlohmann::json bounds_json(const Data& data);

// Reads what Data::save wrote for `kind`; throws RuntimeError on damaged data.
DataPtr load_data(DataKind kind, std::istream& in);

class MeshData : public Data {
 public:
  explicit MeshData(io::Mesh mesh) : mesh_(std::move(mesh)) {}
  const io::Mesh& mesh() const { return mesh_; }
  DataKind kind() const override { return DataKind::kMesh; }
  nlohmann::json summary() const override;
  void save(std::ostream& out) const override;
  bool bounds(Vec3d& lo, Vec3d& hi) const override;

 private:
  io::Mesh mesh_;
};

class InstancesData : public Data {
 public:
  explicit InstancesData(io::Instances instances) : instances_(std::move(instances)) {}
  const io::Instances& instances() const { return instances_; }
  // The placed prototypes as one mesh, made on first use and kept (thread-safe).
  std::shared_ptr<const MeshData> flattened() const;
  DataKind kind() const override { return DataKind::kInstances; }
  nlohmann::json summary() const override;
  void save(std::ostream& out) const override;
  bool bounds(Vec3d& lo, Vec3d& hi) const override;

 private:
  io::Instances instances_;
  mutable std::once_flag flattened_once_;
  mutable std::shared_ptr<const MeshData> flattened_;
};

class LevelSetData : public Data {
 public:
  // `details` adds node-specific figures to the report (e.g. ambiguous voxels).
  explicit LevelSetData(volume::LevelSet level_set, nlohmann::json details = nlohmann::json::object())
      : level_set_(std::move(level_set)), details_(std::move(details)) {}
  const volume::LevelSet& level_set() const { return level_set_; }
  DataKind kind() const override { return DataKind::kLevelSet; }
  nlohmann::json summary() const override;
  void save(std::ostream& out) const override;
  bool bounds(Vec3d& lo, Vec3d& hi) const override;

 private:
  volume::LevelSet level_set_;
  nlohmann::json details_;
};

class PointsData : public Data {
 public:
  explicit PointsData(io::PointCloud points) : points_(std::move(points)) {}
  const io::PointCloud& points() const { return points_; }
  DataKind kind() const override { return DataKind::kPoints; }
  nlohmann::json summary() const override;
  void save(std::ostream& out) const override;
  bool bounds(Vec3d& lo, Vec3d& hi) const override;

 private:
  io::PointCloud points_;
};

class SkeletonData : public Data {
 public:
  explicit SkeletonData(skeleton::Skeleton skeleton, nlohmann::json details = nlohmann::json::object())
      : skeleton_(std::move(skeleton)), details_(std::move(details)) {}
  const skeleton::Skeleton& skeleton() const { return skeleton_; }
  DataKind kind() const override { return DataKind::kSkeleton; }
  nlohmann::json summary() const override;
  void save(std::ostream& out) const override;
  bool bounds(Vec3d& lo, Vec3d& hi) const override;

 private:
  skeleton::Skeleton skeleton_;
  nlohmann::json details_;
};

// The result of an output node: the files it wrote.
class FilesData : public Data {
 public:
  explicit FilesData(std::vector<std::filesystem::path> files) : files_(std::move(files)) {}
  const std::vector<std::filesystem::path>& files() const { return files_; }
  DataKind kind() const override { return DataKind::kNone; }
  nlohmann::json summary() const override;
  void save(std::ostream& out) const override;

 private:
  std::vector<std::filesystem::path> files_;
};

}  // namespace scatree::graph
