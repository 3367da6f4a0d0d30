// The PLY reader, through both of its users: meshes (io::read_mesh_bytes) and point clouds
// (io::read_point_bytes), as io::read_mesh_file and io::read_point_file call them.
#include "fuzz_support.h"
#include "io/mesh_files.h"
#include "io/point_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scatree;
  const std::string_view bytes = fuzz::bytes_of(data, size);
  fuzz::check_reader("fuzz.ply", [&] { io::read_mesh_bytes(bytes, io::MeshFormat::kPly, "fuzz.ply"); });
  fuzz::check_reader("fuzz.ply", [&] { io::read_point_bytes(bytes, io::PointFormat::kPly, "fuzz.ply", {}); });
  return 0;
}
