#include "io/skeleton_files.h"

#include <cstdio>
#include <fstream>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

template <class T>
void put(std::ofstream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

void write_ply(const skeleton::Skeleton& s, std::ofstream& out) {
  std::size_t edges = 0;
  for (std::int32_t p : s.parent) edges += p >= 0;
  out << "ply\nformat binary_little_endian 1.0\ncomment scatree skeleton: parent is -1 at a root\n"
      << "element vertex " << s.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "property float radius\nproperty int parent\nproperty int depth\nproperty int tree\n"
      << "element edge " << edges << "\nproperty int vertex1\nproperty int vertex2\n"
      << "element leaf " << s.leaves.size() << "\nproperty int node\nproperty float x\nproperty float y\n"
      << "property float z\nproperty float qx\nproperty float qy\nproperty float qz\nproperty float qw\n"
      << "property float scale\nproperty int type\nend_header\n";
  for (std::size_t i = 0; i < s.size(); ++i) {
    put(out, static_cast<float>(s.positions[i].x));
    put(out, static_cast<float>(s.positions[i].y));
    put(out, static_cast<float>(s.positions[i].z));
    put(out, s.radius[i]);
    put(out, s.parent[i]);
    put(out, s.depth[i]);
    put(out, s.tree[i]);
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.parent[i] < 0) continue;
    put(out, s.parent[i]);
    put(out, static_cast<std::int32_t>(i));
  }
  for (const skeleton::LeafSpot& leaf : s.leaves) {
    put(out, leaf.node);
    put(out, leaf.position.x);
    put(out, leaf.position.y);
    put(out, leaf.position.z);
    for (float q : leaf.orientation) put(out, q);
    put(out, leaf.scale);
    put(out, leaf.type);
  }
}

void write_obj(const skeleton::Skeleton& s, std::ofstream& out) {
  out << "# scatree skeleton: " << s.size() << " nodes, one polyline per unbranched run\n";
  char line[96];
  for (const Vec3d& p : s.positions) {
    std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    out << line;
  }
  const auto children = s.children();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::int32_t p = s.parent[i];
    if (p < 0) continue;
    // A run starts where the parent is a root or branches; it follows single children.
    const bool continues = s.parent[static_cast<std::size_t>(p)] >= 0 && children[static_cast<std::size_t>(p)].size() == 1;
    if (continues) continue;
    out << "l " << p + 1 << " " << i + 1;
    std::size_t node = i;
    while (children[node].size() == 1) {
      node = static_cast<std::size_t>(children[node][0]);
      out << " " << node + 1;
    }
    out << "\n";
  }
}

}  // namespace

void write_skeleton_file(const skeleton::Skeleton& skeleton, const fs::path& path) {
  const std::string extension = path.extension().string();
  if (extension != ".ply" && extension != ".obj") {
    throw RuntimeError(path.string() + ": skeletons are written as .ply or .obj");
  }
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path(), std::ios::binary);
    if (extension == ".ply") write_ply(skeleton, out);
    else write_obj(skeleton, out);
    out.close();
    if (!out) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

}  // namespace scatree::io
