#include "houdini_like_graph/data.h"

#include <istream>
#include <ostream>

#include "core/error.h"

namespace scatree::graph {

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
    default: throw RuntimeError(std::string("no cache format for ") + data_kind_name(kind));
  }
}

}  // namespace scatree::graph
