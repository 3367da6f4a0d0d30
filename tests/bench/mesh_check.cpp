// Prints check_mesh's report of a mesh file (.ply, .obj, .stl, .off) as one JSON line, for the
// benchmarks that check what a long run made (tests/bench/scale/bench_scale.py). With --pieces,
// then one line per piece, largest first: its faces, signed volume and bounding box.
//   bench_mesh_check FILE [--pieces]
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <map>
#include <exception>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "io/mesh_files.h"
#include "meshing/cleanup.h"
#include "meshing/mesh_checks.h"

int main(int argc, char** argv) {
  const bool pieces = argc == 3 && std::strcmp(argv[2], "--pieces") == 0;
  if (argc != 2 && !pieces) {
    std::fprintf(stderr, "usage: bench_mesh_check FILE [--pieces]\n");
    return 2;
  }
  try {
    // Read whole, past the 1 GiB scatree takes as input: a hero tree's mesh is larger.
    const auto format = scatree::io::mesh_format_for(argv[1]);
    if (!format) throw std::runtime_error("not a mesh file: " + std::string(argv[1]));
    std::ifstream in(argv[1], std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw std::runtime_error("cannot read " + std::string(argv[1]));
    const scatree::io::Mesh mesh = scatree::io::read_mesh_bytes(bytes, *format, argv[1]);
    const scatree::meshing::MeshReport r = scatree::meshing::check_mesh(mesh, false);
    std::printf(
        "{\"vertices\": %zu, \"faces\": %zu, \"boundary_edges\": %zu, \"non_manifold_edges\": %zu, "
        "\"non_manifold_vertices\": %zu, \"components\": %zu, \"genus\": %ld, \"closed_manifold\": %s}\n",
        r.vertices, r.faces, r.boundary_edges, r.non_manifold_edges, r.non_manifold_vertices, r.components, r.genus(),
        r.closed_manifold() ? "true" : "false");
    if (pieces) {
      struct Piece {
        std::size_t faces = 0;
        double volume = 0;  // signed: below 0 for a cavity, a piece wound inside out
        std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
      };
      const std::vector<std::uint32_t> piece_of = scatree::meshing::pieces_of(mesh);
      std::map<std::uint32_t, Piece> by_name;
      for (const auto& t : mesh.triangles) {
        Piece& piece = by_name[piece_of[t[0]]];
        ++piece.faces;
        const scatree::Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
        piece.volume += (a ^ (b % c)) / 6;
        for (const std::uint32_t v : t) {
          for (int a = 0; a < 3; ++a) {
            piece.lo[a] = std::min(piece.lo[a], mesh.positions[v][a]);
            piece.hi[a] = std::max(piece.hi[a], mesh.positions[v][a]);
          }
        }
      }
      std::vector<Piece> list;
      for (const auto& [name, piece] : by_name) list.push_back(piece);
      std::sort(list.begin(), list.end(), [](const Piece& a, const Piece& b) { return a.faces > b.faces; });
      for (const Piece& p : list) {
        std::printf("{\"faces\": %zu, \"volume\": %.9g, \"lo\": [%.6f, %.6f, %.6f], \"hi\": [%.6f, %.6f, %.6f]}\n", p.faces,
                    p.volume, p.lo[0], p.lo[1], p.lo[2], p.hi[0], p.hi[1], p.hi[2]);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mesh_check: %s\n", e.what());
    return 1;
  }
  return 0;
}
