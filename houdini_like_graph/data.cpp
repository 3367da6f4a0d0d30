#include "houdini_like_graph/data.h"

#include <istream>
#include <ostream>

#include "core/error.h"

namespace scatree::graph {
namespace {

// Node-specific report figures travel with a cached result, as length-prefixed JSON.
void write_details(std::ostream& out, const nlohmann::json& details) {
  const std::string text = details.dump();
  const std::uint64_t size = text.size();
  out.write(reinterpret_cast<const char*>(&size), sizeof(size));
  out.write(text.data(), static_cast<std::streamsize>(size));
}

nlohmann::json read_details(std::istream& in) {
  std::uint64_t size = 0;
  in.read(reinterpret_cast<char*>(&size), sizeof(size));
  if (!in || size > (1u << 20)) throw RuntimeError("damaged cache data");
  std::string text(size, '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (!in) throw RuntimeError("damaged cache data");
  return nlohmann::json::parse(text);
}

}  // namespace

const char* data_kind_name(DataKind kind) {
  switch (kind) {
    case DataKind::kNone: return "nothing";
    case DataKind::kMesh: return "mesh";
    case DataKind::kPoints: return "points";
    case DataKind::kLevelSet: return "level set";
    case DataKind::kSkeleton: return "skeleton";
  }
  return "?";
}

const char* data_kind_article(DataKind kind) {
  switch (kind) {
    case DataKind::kNone: return "nothing";
    case DataKind::kMesh: return "a mesh";
    case DataKind::kPoints: return "points";
    case DataKind::kLevelSet: return "a level set";
    case DataKind::kSkeleton: return "a skeleton";
  }
  return "?";
}

nlohmann::json MeshData::summary() const {
  return {{"vertices", mesh_.positions.size()}, {"faces", mesh_.triangles.size()}};
}

void MeshData::save(std::ostream& out) const { io::write_mesh_binary(mesh_, out); }

bool MeshData::bounds(Vec3d& lo, Vec3d& hi) const {
  if (mesh_.positions.empty()) return false;
  lo = Vec3d(mesh_.positions.front()), hi = lo;
  for (const Vec3f& p : mesh_.positions) {
    lo = Vec3d(std::min(lo.x, double(p.x)), std::min(lo.y, double(p.y)), std::min(lo.z, double(p.z)));
    hi = Vec3d(std::max(hi.x, double(p.x)), std::max(hi.y, double(p.y)), std::max(hi.z, double(p.z)));
  }
  return true;
}

nlohmann::json LevelSetData::summary() const {
  nlohmann::json out = details_;
  out["active_voxels"] = level_set_.active_voxels();
  out["voxel_size"] = level_set_.voxel_size();
  return out;
}

void LevelSetData::save(std::ostream& out) const {
  write_details(out, details_);
  level_set_.save(out);
}

nlohmann::json PointsData::summary() const { return {{"points", points_.size()}}; }

void PointsData::save(std::ostream& out) const { io::write_points_binary(points_, out); }

nlohmann::json SkeletonData::summary() const {
  nlohmann::json out = details_;
  out["nodes"] = skeleton_.size();
  out["leaves"] = skeleton_.leaves.size();
  out["trees"] = skeleton_.trees;
  out["iterations"] = skeleton_.iterations;
  return out;
}

void SkeletonData::save(std::ostream& out) const {
  write_details(out, details_);
  skeleton::write_skeleton_binary(skeleton_, out);
}

nlohmann::json FilesData::summary() const {
  nlohmann::json files = nlohmann::json::array();
  for (const auto& file : files_) files.push_back(file.string());
  return {{"files", files}};
}

void FilesData::save(std::ostream&) const {
  throw RuntimeError("internal: the result of an output node is never cached");
}


DataPtr load_data(DataKind kind, std::istream& in) {
  switch (kind) {
    case DataKind::kMesh: return std::make_shared<MeshData>(io::read_mesh_binary(in));
    case DataKind::kPoints: return std::make_shared<PointsData>(io::read_points_binary(in));
    case DataKind::kSkeleton: {
      const nlohmann::json details = read_details(in);
      return std::make_shared<SkeletonData>(skeleton::read_skeleton_binary(in), details);
    }
    case DataKind::kLevelSet: {
      const nlohmann::json details = read_details(in);
      return std::make_shared<LevelSetData>(volume::LevelSet::load(in), details);
    }
    default: throw RuntimeError(std::string("no cache format for ") + data_kind_name(kind));
  }
}

}  // namespace scatree::graph
