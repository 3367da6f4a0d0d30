// The OBJ mesh reader (io::read_mesh_bytes, which io::read_mesh_file calls).
#include "fuzz_support.h"
#include "io/mesh_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  scatree::fuzz::check_reader("fuzz.obj", [&] {
    scatree::io::read_mesh_bytes(scatree::fuzz::bytes_of(data, size), scatree::io::MeshFormat::kObj, "fuzz.obj");
  });
  return 0;
}
