#include "io/mesh.h"

#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>
#include <string>

namespace scatree::io {
namespace {

constexpr char kMagic[8] = {'S', 'C', 'T', 'M', 'E', 'S', 'H', '1'};

template <class T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <class T>
void get(std::istream& in, T& value) {
  in.read(reinterpret_cast<char*>(&value), sizeof(T));
  if (!in) throw RuntimeError("truncated mesh data");
}

}  // namespace

void validate_mesh(const Mesh& mesh) {
  if (mesh.positions.empty() || mesh.triangles.empty()) {
    throw MeshError("empty mesh: " + std::to_string(mesh.positions.size()) + " vertices and " +
                    std::to_string(mesh.triangles.size()) + " faces");
  }
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw MeshError("vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or infinity)");
    }
  }
  bool any_area = false;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    for (std::uint32_t index : t) {
      if (index >= mesh.positions.size()) {
        throw MeshError("face " + std::to_string(f) + " refers to vertex " + std::to_string(index) +
                        ", but the mesh has " + std::to_string(mesh.positions.size()) +
                        " vertices");
      }
    }
    if (!any_area) {
      const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
      any_area = ((b - a) % (c - a)).length2() > 0.0;
    }
  }
  if (!any_area) throw MeshError("every face of the mesh has zero area");
}

void transform_mesh(Mesh& mesh, const Mat44d& matrix) {
  for (Vec3f& p : mesh.positions) {
    Vec3d q;
    matrix.multVecMatrix(Vec3d(p), q);
    p = Vec3f(q);
  }
  if (matrix.determinant() < 0.0) {
    for (Triangle& t : mesh.triangles) std::swap(t[1], t[2]);
  }
}

Mesh merge_meshes(const std::vector<const Mesh*>& meshes) {
  Mesh out;
  for (const Mesh* mesh : meshes) {
    const auto offset = static_cast<std::uint32_t>(out.positions.size());
    out.positions.insert(out.positions.end(), mesh->positions.begin(), mesh->positions.end());
    for (const Triangle& t : mesh->triangles) {
      out.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    }
  }
  return out;
}

void write_mesh_binary(const Mesh& mesh, std::ostream& out) {
  out.write(kMagic, sizeof(kMagic));
  put(out, static_cast<std::uint64_t>(mesh.positions.size()));
  put(out, static_cast<std::uint64_t>(mesh.triangles.size()));
  out.write(reinterpret_cast<const char*>(mesh.positions.data()),
            static_cast<std::streamsize>(mesh.positions.size() * sizeof(Vec3f)));
  out.write(reinterpret_cast<const char*>(mesh.triangles.data()),
            static_cast<std::streamsize>(mesh.triangles.size() * sizeof(Triangle)));
}

Mesh read_mesh_binary(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) throw RuntimeError("not mesh data");
  std::uint64_t vertex_count = 0, face_count = 0;
  get(in, vertex_count);
  get(in, face_count);
  Mesh mesh;
  mesh.positions.resize(vertex_count);
  mesh.triangles.resize(face_count);
  in.read(reinterpret_cast<char*>(mesh.positions.data()),
          static_cast<std::streamsize>(vertex_count * sizeof(Vec3f)));
  in.read(reinterpret_cast<char*>(mesh.triangles.data()),
          static_cast<std::streamsize>(face_count * sizeof(Triangle)));
  if (!in) throw RuntimeError("truncated mesh data");
  return mesh;
}

}  // namespace scatree::io
