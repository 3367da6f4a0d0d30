// A round trip through the binary: file_mesh -> transform -> rop_geometry, each format read back
// by the test's own readers and compared with the transform computed here.
#include <cmath>

#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;

namespace {

class RoundTrip : public test::ScratchTest {};

// Rotate 90 degrees about Z, scale by (2, 3, 1) first, translate by (1, -2, 0.5); written out by
// hand: scale, then (x, y) -> (-y, x), then add.
std::array<double, 3> expected(const std::array<double, 3>& p) {
  const double sx = 2 * p[0], sy = 3 * p[1], sz = p[2];
  return {-sy + 1, sx - 2, sz + 0.5};
}

}  // namespace

TEST_F(RoundTrip, TransformedMeshComesBackInEveryFormat) {
  // A tetrahedron with a quad-free, irregular layout and non-round coordinates.
  const std::vector<std::array<double, 3>> points = {
      {0.125, -0.5, 0.25}, {1.75, 0.0625, -0.375}, {0.3, 1.2, 0.7}, {-0.45, 0.55, 1.9}};
  const std::vector<std::array<long, 3>> faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  std::string obj;
  for (const auto& p : points) obj += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  for (const auto& f : faces) obj += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " + std::to_string(f[2] + 1) + "\n";
  test::write_text(dir_ / "in.obj", obj);
  const std::string original = test::read_text(dir_ / "in.obj");
  test::write_text(dir_ / "g.json", R"({
    "format": "scatree-graph/1",
    "nodes": {
      "load": {"type": "file_mesh", "params": {"path": "in.obj"}},
      "move": {"type": "transform", "inputs": ["load"],
               "params": {"scale": [2, 3, 1], "rotate": [0, 0, 90], "translate": [1, -2, 0.5]}},
      "obj":  {"type": "rop_geometry", "inputs": ["move"], "params": {"path": "out/t.obj"}},
      "ply":  {"type": "rop_geometry", "inputs": ["move"], "params": {"path": "out/t.ply"}},
      "stl":  {"type": "rop_geometry", "inputs": ["move"], "params": {"path": "out/t.stl"}}
    }
  })");
  const auto result = test::run_scatree({"run", (dir_ / "g.json").string(), "--quiet"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(test::read_text(dir_ / "in.obj"), original) << "the input was touched";

  for (const auto& [name, mesh] : {std::make_pair("obj", test::read_obj(dir_ / "out" / "t.obj")),
                                   std::make_pair("ply", test::read_binary_ply(dir_ / "out" / "t.ply")),
                                   std::make_pair("stl", test::read_binary_stl(dir_ / "out" / "t.stl"))}) {
    ASSERT_EQ(mesh.triangles.size(), faces.size()) << name;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      for (int c = 0; c < 3; ++c) {
        const auto want = expected(points[static_cast<std::size_t>(faces[f][c])]);
        const auto& got = mesh.positions[static_cast<std::size_t>(mesh.triangles[f][c])];
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], 2e-6) << name << " face " << f << " corner " << c;
      }
    }
  }
}
