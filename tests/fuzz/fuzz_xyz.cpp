// The XYZ point reader (io::read_point_bytes, which io::read_point_file calls).
#include "fuzz_support.h"
#include "io/point_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scatree;
  fuzz::check_reader("fuzz.xyz", [&] {
    io::read_point_bytes(fuzz::bytes_of(data, size), io::PointFormat::kXyz, "fuzz.xyz", {});
  });
  return 0;
}
