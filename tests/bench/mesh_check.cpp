// Prints check_mesh's report of a mesh file (.ply, .obj, .stl, .off) as one JSON line, for the
// benchmarks that check what a long run made (tests/bench/scale/bench_scale.py).
//   bench_mesh_check FILE
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "io/mesh_files.h"
#include "meshing/mesh_checks.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: bench_mesh_check FILE\n");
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mesh_check: %s\n", e.what());
    return 1;
  }
  return 0;
}
