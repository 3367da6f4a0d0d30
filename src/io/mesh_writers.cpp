// Mesh writers, by hand: the formats are simple and fixed, and CGAL's writers carry no normals.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/mesh_files.h"
#include "io/text_chunks.h"
#include "io/usd_stage.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

template <class T>
void put(std::ofstream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

Vec3f face_normal(const Mesh& mesh, const Triangle& t) {
  const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
  const Vec3d n = (b - a) % (c - a);
  return n.length() > 0 ? Vec3f(n.normalized()) : Vec3f(0.0f);
}

// Floats in the shortest form that reads back to the same float; formatted on every core.
void write_obj(const Mesh& m, std::ofstream& out) {
  out << "# scatree mesh: " << m.positions.size() << " vertices, " << m.triangles.size() << " triangles\n";
  auto tuple = [](std::string& t, const char* tag, std::initializer_list<float> values) {
    t += tag;
    for (float v : values) t += ' ', append_number(t, v);
  };
  const bool colours = !m.colors.empty();
  write_chunked(out, m.positions.size(), [&](std::string& t, std::size_t i) {
    const Vec3f& p = m.positions[i];
    tuple(t, "v", {p.x, p.y, p.z});
    if (colours) {
      // The common extension: v x y z r g b, colours in sRGB [0, 1].
      char buffer[32];
      for (float c : {m.colors[i].x, m.colors[i].y, m.colors[i].z}) {
        t += ' ';
        t.append(buffer, std::to_chars(buffer, buffer + sizeof(buffer), linear_to_srgb(c), std::chars_format::fixed, 4).ptr);
      }
    }
    t += '\n';
  });
  write_chunked(out, m.uvs.size(), [&](std::string& t, std::size_t i) { tuple(t, "vt", {m.uvs[i].x, m.uvs[i].y}), t += '\n'; });
  write_chunked(out, m.normals.size(), [&](std::string& t, std::size_t i) {
    tuple(t, "vn", {m.normals[i].x, m.normals[i].y, m.normals[i].z}), t += '\n';
  });
  // Each corner's position, UV and normal share its index: "a", "a/a", "a//a" or "a/a/a".
  const char* corner = !m.normals.empty() ? (!m.uvs.empty() ? "/a/a" : "//a") : (!m.uvs.empty() ? "/a" : "");
  write_chunked(out, m.triangles.size(), [&](std::string& t, std::size_t f) {
    t += 'f';
    for (std::uint32_t v : m.triangles[f]) {
      const long long index = static_cast<long long>(v) + 1;
      t += ' ';
      append_number(t, index);
      for (const char* c = corner; *c; ++c) {
        if (*c == 'a') append_number(t, index);
        else t += *c;
      }
    }
    t += '\n';
  });
}

void write_ply(const Mesh& m, std::ofstream& out) {
  const bool normals = !m.normals.empty();
  out << "ply\nformat binary_little_endian 1.0\ncomment scatree mesh\nelement vertex " << m.positions.size()
      << "\nproperty float x\nproperty float y\nproperty float z\n";
  const bool uvs = !m.uvs.empty();
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (uvs) out << "property float s\nproperty float t\n";
  const bool colours = !m.colors.empty();
  if (colours) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out << "element face " << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    put(out, m.positions[i].x), put(out, m.positions[i].y), put(out, m.positions[i].z);
    if (normals) put(out, m.normals[i].x), put(out, m.normals[i].y), put(out, m.normals[i].z);
    if (uvs) put(out, m.uvs[i].x), put(out, m.uvs[i].y);
    if (colours) put(out, linear_to_srgb_byte(m.colors[i].x)), put(out, linear_to_srgb_byte(m.colors[i].y)), put(out, linear_to_srgb_byte(m.colors[i].z));
  }
  for (const Triangle& t : m.triangles) {
    put(out, static_cast<std::uint8_t>(3));
    for (std::uint32_t v : t) put(out, static_cast<std::int32_t>(v));
  }
}

void write_stl(const Mesh& m, std::ofstream& out) {
  char header[80] = {};
  std::snprintf(header, sizeof(header), "scatree mesh, binary STL");
  out.write(header, sizeof(header));
  put(out, static_cast<std::uint32_t>(m.triangles.size()));
  for (const Triangle& t : m.triangles) {
    const Vec3f n = face_normal(m, t);
    put(out, n.x), put(out, n.y), put(out, n.z);
    for (std::uint32_t v : t) put(out, m.positions[v].x), put(out, m.positions[v].y), put(out, m.positions[v].z);
    put(out, static_cast<std::uint16_t>(0));
  }
}

void write_off(const Mesh& m, std::ofstream& out) {
  out << "OFF\n" << m.positions.size() << " " << m.triangles.size() << " 0\n";
  write_chunked(out, m.positions.size(), [&](std::string& t, std::size_t i) {
    const Vec3f& p = m.positions[i];
    append_number(t, p.x), t += ' ', append_number(t, p.y), t += ' ', append_number(t, p.z), t += '\n';
  });
  write_chunked(out, m.triangles.size(), [&](std::string& t, std::size_t f) {
    t += '3';
    for (std::uint32_t v : m.triangles[f]) t += ' ', append_number(t, static_cast<long long>(v));
    t += '\n';
  });
}

}  // namespace

const std::vector<std::string>& writable_mesh_extensions() {
  static const std::vector<std::string> extensions = {".obj", ".ply", ".stl", ".off", ".usda"};
  return extensions;
}

void write_mesh_file(const Mesh& mesh, const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
  const auto& known = writable_mesh_extensions();
  if (std::find(known.begin(), known.end(), extension) == known.end()) {
    throw RuntimeError(path.string() + ": cannot write mesh format '" + extension + "'; expected .obj, .ply, .stl, .off or .usda");
  }
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path(), std::ios::binary);
    if (extension == ".obj") write_obj(mesh, out);
    else if (extension == ".ply") write_ply(mesh, out);
    else if (extension == ".stl") write_stl(mesh, out);
    else if (extension == ".off") write_off(mesh, out);
    else write_usd_mesh(mesh, usd_prim_name(path.stem().string(), "mesh_"), out);
    out.close();
    if (!out) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

}  // namespace scatree::io
