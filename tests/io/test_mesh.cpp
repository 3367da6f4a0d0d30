#include <cmath>
#include <sstream>

#include "io/mesh.h"
#include "io/mesh_files.h"
#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using scatree::test::ScratchTest;

namespace {

double signed_volume(const io::Mesh& mesh) {
  double volume = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3d a(mesh.positions[t[0]]), b(mesh.positions[t[1]]), c(mesh.positions[t[2]]);
    volume += (a ^ (b % c)) / 6.0;
  }
  return volume;
}

const char* kCubeObj =
    "# unit cube, quads, counter-clockwise from outside\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

std::string message_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

class MeshFiles : public ScratchTest {};

TEST_F(MeshFiles, QuadsBecomeTrianglesWithTheSolidVolume) {
  test::write_text(dir_ / "cube.obj", kCubeObj);
  const io::Mesh mesh = io::read_mesh_file(dir_ / "cube.obj");
  EXPECT_EQ(mesh.positions.size(), 8u);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_NEAR(signed_volume(mesh), 1.0, 1e-9);
}

TEST_F(MeshFiles, EveryFormatRoundTripsExactly) {
  test::write_text(dir_ / "cube.obj", kCubeObj);
  io::Mesh mesh = io::read_mesh_file(dir_ / "cube.obj");
  io::transform_mesh(mesh, compose_transform(Vec3d(0.1, 0.2, 0.3), Vec3d(10, 20, 30), Vec3d(1.5, 1.5, 1.5)));
  for (const char* name : {"a.obj", "a.ply", "a.off", "a.stl"}) {
    io::write_mesh_file(mesh, dir_ / name);
    const io::Mesh back = io::read_mesh_file(dir_ / name);
    ASSERT_EQ(back.triangles.size(), mesh.triangles.size()) << name;
    EXPECT_NEAR(signed_volume(back), signed_volume(mesh), 1e-6) << name;
    // Every corner of every face comes back at the same position (STL re-indexes vertices).
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(back.positions[back.triangles[f][c]], mesh.positions[mesh.triangles[f][c]]) << name;
      }
    }
  }
  EXPECT_TRUE(test::temporary_files(dir_).empty());
}

TEST_F(MeshFiles, BrokenFilesGetClearErrors) {
  test::write_text(dir_ / "empty.obj", "");
  EXPECT_NE(message_of([&] { io::read_mesh_file(dir_ / "empty.obj"); }).find("empty mesh"), std::string::npos);
  test::write_text(dir_ / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_NE(message_of([&] { io::read_mesh_file(dir_ / "range.obj"); }).find("range.obj"), std::string::npos);
  test::write_text(dir_ / "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
  EXPECT_NE(message_of([&] { io::read_mesh_file(dir_ / "flat.obj"); }).find("zero area"), std::string::npos);
  EXPECT_NE(message_of([&] { io::read_mesh_file(dir_ / "nothing.obj"); }).find("no such file"), std::string::npos);
  EXPECT_NE(message_of([&] { io::read_mesh_file(dir_ / "mesh.abc"); }).find("unknown mesh format"), std::string::npos);
}

TEST(Mesh, ValidationNamesTheBadVertexOrFace) {
  io::Mesh mesh;
  mesh.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  mesh.triangles = {{0, 1, 3}};
  EXPECT_NE(message_of([&] { io::validate_mesh(mesh); }).find("face 0 refers to vertex 3"), std::string::npos);
  mesh.triangles = {{0, 1, 2}};
  mesh.positions[1].y = std::nanf("");
  EXPECT_NE(message_of([&] { io::validate_mesh(mesh); }).find("vertex 1 has a non-finite"), std::string::npos);
}

TEST(Mesh, MirroringKeepsTheVolumePositive) {
  io::Mesh mesh;
  mesh.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, 1)};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  const double before = signed_volume(mesh);
  ASSERT_NEAR(before, 1.0 / 6.0, 1e-9);
  io::transform_mesh(mesh, compose_transform(Vec3d(0), Vec3d(0), Vec3d(-2, 1, 1)));
  EXPECT_NEAR(signed_volume(mesh), 2.0 / 6.0, 1e-9);
}

TEST(Mesh, MergeOffsetsIndicesAndBinaryFormRoundTrips) {
  io::Mesh a;
  a.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  a.triangles = {{0, 1, 2}};
  io::Mesh b = a;
  io::transform_mesh(b, compose_transform(Vec3d(5, 0, 0), Vec3d(0), Vec3d(1)));
  const io::Mesh merged = io::merge_meshes({&a, &b});
  ASSERT_EQ(merged.positions.size(), 6u);
  EXPECT_EQ(merged.triangles[1], (io::Triangle{3, 4, 5}));
  EXPECT_EQ(merged.positions[3], Vec3f(5, 0, 0));
  std::stringstream bytes;
  io::write_mesh_binary(merged, bytes);
  const io::Mesh back = io::read_mesh_binary(bytes);
  EXPECT_EQ(back.positions, merged.positions);
  EXPECT_EQ(back.triangles, merged.triangles);
  std::stringstream truncated(bytes.str().substr(0, 20));
  EXPECT_THROW(io::read_mesh_binary(truncated), RuntimeError);
}

TEST(Mesh, VertexNormalsOfACubeCornerPointAlongItsDiagonal) {
  // Each corner of a triangulated cube meets three faces; angle weighting makes the normal the
  // normalised diagonal however the faces are split, which plain face averaging does not.
  io::Mesh cube;
  for (int i = 0; i < 8; ++i) cube.positions.emplace_back(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1));
  // Quads (counter-clockwise from outside) split along alternating diagonals.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int q = 0; q < 6; ++q) {
    const auto* v = quads[q];
    if (q % 2 == 0) {
      cube.triangles.push_back({std::uint32_t(v[0]), std::uint32_t(v[1]), std::uint32_t(v[2])});
      cube.triangles.push_back({std::uint32_t(v[0]), std::uint32_t(v[2]), std::uint32_t(v[3])});
    } else {
      cube.triangles.push_back({std::uint32_t(v[0]), std::uint32_t(v[1]), std::uint32_t(v[3])});
      cube.triangles.push_back({std::uint32_t(v[1]), std::uint32_t(v[2]), std::uint32_t(v[3])});
    }
  }
  ASSERT_NEAR(signed_volume(cube), 1.0, 1e-9);
  io::compute_vertex_normals(cube);
  ASSERT_EQ(cube.normals.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    const Vec3d diagonal = (Vec3d(cube.positions[i]) - Vec3d(0.5)).normalized();
    EXPECT_NEAR(Vec3d(cube.normals[i]) ^ diagonal, 1.0, 1e-6) << "corner " << i;
  }
}
