// The mesh and point readers on hostile files, as the fuzz targets (tests/fuzz) found them: each
// is refused at once, with a RuntimeError that names the file, and nothing printed on stderr.
#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "io/input.h"
#include "io/mesh.h"
#include "io/mesh_files.h"
#include "io/point_files.h"
#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using scatree::test::ScratchTest;

namespace {

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <class T>
std::string little_endian(T value) {
  std::string bytes(sizeof(T), '\0');
  std::memcpy(bytes.data(), &value, sizeof(T));
  return bytes;
}

// The message of the RuntimeError `read` throws, checked to start with `path` and to come fast
// and quietly.
std::string refusal(const fs::path& path, const std::function<void()>& read) {
  testing::internal::CaptureStderr();
  const auto start = std::chrono::steady_clock::now();
  std::string message = "(no error)";
  try {
    read();
  } catch (const RuntimeError& e) {
    message = e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(message.rfind(path.string(), 0), 0u) << message;
  EXPECT_EQ(printed, "") << "the reader printed on stderr";
  EXPECT_LT(seconds, 2.0 * test::time_scale()) << message;
  return message;
}

std::string mesh_refusal(const fs::path& path) {
  return refusal(path, [&] { io::read_mesh_file(path); });
}

std::string points_refusal(const fs::path& path) {
  return refusal(path, [&] { io::read_point_file(path, {}); });
}

const char* kTetrahedronVertices = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
const char* kTetrahedronFaces = "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";

}  // namespace

class Readers : public ScratchTest {};

TEST_F(Readers, PlyCountsTheFileCannotHoldFailAtOnce) {
  const fs::path path = dir_ / "forged.ply";
  test::write_text(path, "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                         "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                         "end_header\n" + std::string(64, '\0'));
  EXPECT_NE(mesh_refusal(path).find("promises 1000000000000 vertex items"), std::string::npos);
  EXPECT_NE(points_refusal(path).find("promises 1000000000000 vertex items"), std::string::npos);
}

TEST_F(Readers, APlyListLongerThanTheFileFailsAtOnce) {
  // One face whose uint list length claims four billion indices: CGAL allocated 16 GB for it.
  const fs::path path = dir_ / "long_list.ply";
  std::string body;
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) body += little_endian(v);
  body += little_endian<std::uint32_t>(0xffffffffu) + little_endian<std::int32_t>(0);
  write_bytes(path, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n" + body);
  EXPECT_NE(mesh_refusal(path).find("4294967295, more values than the rest of the file can hold"), std::string::npos);
  // A signed length of -1 came out of CGAL as std::length_error "vector::_M_default_append".
  const fs::path negative = dir_ / "negative_list.ply";
  test::write_text(negative, std::string("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list char int vertex_indices\n"
                                         "end_header\n") + kTetrahedronVertices + "-1 0 1 2\n");
  EXPECT_NE(mesh_refusal(negative).find("the length of property 'vertex_indices' of face 0 is -1"), std::string::npos);
}

TEST_F(Readers, APlyVertexWithoutCoordinatesIsAnError) {
  // CGAL read the missing coordinate as 0.
  const fs::path path = dir_ / "no_z.ply";
  test::write_text(path, std::string("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                     "element face 4\nproperty list uchar int vertex_indices\nend_header\n") +
                             "0 0\n1 0\n0 1\n0 0\n" + kTetrahedronFaces);
  EXPECT_NE(mesh_refusal(path).find("no 'z' coordinate"), std::string::npos);
  EXPECT_NE(points_refusal(path).find("no 'z' coordinate"), std::string::npos);
}

TEST_F(Readers, PlyCoordinatesOfAnyNumericTypeRead) {
  // CGAL asserted (and without assertions dereferenced null) on integer coordinates, and looped
  // over the 10^18 items of an element without properties.
  const fs::path path = dir_ / "int_coordinates.ply";
  test::write_text(path, std::string("ply\nformat ascii 1.0\nelement vertex 4\nproperty int x\nproperty uchar y\n"
                                     "property short z\nelement empty 1000000000000000000\n"
                                     "element face 4\nproperty list uchar int vertex_indices\nend_header\n") +
                             kTetrahedronVertices + kTetrahedronFaces);
  const io::Mesh mesh = io::read_mesh_file(path);
  EXPECT_EQ(mesh.positions.size(), 4u);
  EXPECT_EQ(mesh.triangles.size(), 4u);
  EXPECT_EQ(mesh.positions[3], Vec3f(0, 0, 1));
}

TEST_F(Readers, OffCountsTheFileCannotHoldFailAtOnce) {
  const fs::path vertices = dir_ / "forged.off";
  test::write_text(vertices, "OFF\n1000000000000 1 0\n0 0 0\n");
  EXPECT_NE(mesh_refusal(vertices).find("promises 1000000000000 vertices"), std::string::npos);
  // A face claiming a trillion corners: CGAL allocated them (and cast the count from a double).
  const fs::path corners = dir_ / "corners.off";
  test::write_text(corners, std::string("OFF\n4 1 0\n") + kTetrahedronVertices + "1000000000000 0 1 2\n");
  EXPECT_NE(mesh_refusal(corners).find("corners.off:7: face 0: expected 1000000000000 vertex indices"),
            std::string::npos);
  const fs::path negative = dir_ / "negative.off";
  test::write_text(negative, std::string("OFF\n4 1 0\n") + kTetrahedronVertices + "-3 0 1 2\n");
  EXPECT_NE(mesh_refusal(negative).find("negative.off:7: face 0: expected its number of corners"), std::string::npos);
  // CGAL cast this count from a double to std::size_t (undefined behaviour) and read 0 corners.
  const fs::path huge = dir_ / "huge.off";
  test::write_text(huge, std::string("OFF\n4 1 0\n") + kTetrahedronVertices + "1e300 0 1 2\n");
  EXPECT_NE(mesh_refusal(huge).find("huge.off:7: face 0: expected its number of corners"), std::string::npos);
}

TEST_F(Readers, OffVariantsRead) {
  const fs::path path = dir_ / "colours.off";
  test::write_text(path, "# a comment\nCOFF 4 4 0\n0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n0 1 0 255 0 0 255\n"
                         "0 0 1 255 0 0 255\n\n3 0 2 1 0.5 0.5 0.5\n3 0 1 3\n3 1 2 3 # last but one\n3 0 3 2\n");
  const io::Mesh mesh = io::read_mesh_file(path);
  EXPECT_EQ(mesh.triangles.size(), 4u);
  EXPECT_EQ(mesh.positions[2], Vec3f(0, 1, 0));
}

TEST_F(Readers, TextFilesWithNulBytesAreRefused) {
  const fs::path obj = dir_ / "zeros.obj";
  write_bytes(obj, std::string("v 0 0 0\n") + std::string(4096, '\0'));
  EXPECT_NE(mesh_refusal(obj).find("zeros.obj:2: a NUL byte"), std::string::npos);
  const fs::path xyz = dir_ / "zeros.xyz";
  write_bytes(xyz, std::string(100, '\0'));
  EXPECT_NE(points_refusal(xyz).find("zeros.xyz:1: a NUL byte"), std::string::npos);
}

TEST_F(Readers, FilesLargerThanTheLimitAreRefusedWithoutReading) {
  // A sparse 2 GiB file of zeros: refused from its size, before a byte is read.
  for (const char* name : {"sparse.obj", "sparse.ply", "sparse.stl", "sparse.off"}) {
    const fs::path path = dir_ / name;
    { std::ofstream create(path); }
    fs::resize_file(path, std::uint64_t(2) << 30);
    EXPECT_NE(mesh_refusal(path).find("more than the 1024 MiB"), std::string::npos);
  }
  const fs::path points = dir_ / "sparse.xyz";
  { std::ofstream create(points); }
  fs::resize_file(points, io::kMaxInputFileBytes + 1);
  EXPECT_NE(points_refusal(points).find("more than the 1024 MiB"), std::string::npos);
}

TEST_F(Readers, OnlyRegularFilesAreRead) {
  fs::create_directories(dir_ / "folder.obj");
  EXPECT_NE(mesh_refusal(dir_ / "folder.obj").find("not a regular file"), std::string::npos);
  const fs::path pipe = dir_ / "pipe.xyz";
  ASSERT_EQ(::mkfifo(pipe.c_str(), 0600), 0);
  EXPECT_NE(points_refusal(pipe).find("not a regular file"), std::string::npos);
  EXPECT_NE(points_refusal(dir_ / "missing.xyz").find("no such file"), std::string::npos);
}

TEST_F(Readers, XyzErrorsNameTheLineAndPrintNothing) {
  // CGAL printed "Error line 2 of file (incomplete normal coordinates)" on stderr, then a vaguer error.
  const fs::path path = dir_ / "four.xyz";
  test::write_text(path, "0 0 0\n1 2 3 4\n");
  EXPECT_NE(points_refusal(path).find("four.xyz:2: expected 'x y z' or 'x y z nx ny nz', got 4 numbers"),
            std::string::npos);
  const fs::path word = dir_ / "word.xyz";
  test::write_text(word, "0 0 zero\n");
  EXPECT_NE(points_refusal(word).find("word.xyz:1: expected a number, got 'zero'"), std::string::npos);
  const fs::path empty = dir_ / "comments.xyz";
  test::write_text(empty, "# nothing\n\n");
  EXPECT_NE(points_refusal(empty).find("the file has no points"), std::string::npos);
}

TEST_F(Readers, PointPlyRoundTripsItsAttributes) {
  io::PointCloud points;
  points.push_back(Vec3f(0, 1, 2), 0.5f, 0.05f, -1.0f, 0.25f, 3);
  points.push_back(Vec3f(-1, 0.5f, 1e-3f), 0.4f, 0.06f, 1.0f, 0.0f, 7);
  io::write_point_ply(points, dir_ / "points.ply");
  const io::PointCloud back = io::read_point_file(dir_ / "points.ply", {});
  EXPECT_EQ(back.positions, points.positions);
  EXPECT_EQ(back.influence_radius, points.influence_radius);
  EXPECT_EQ(back.kill_distance, points.kill_distance);
  EXPECT_EQ(back.weight, points.weight);
  EXPECT_EQ(back.leaf_chance, points.leaf_chance);
  EXPECT_EQ(back.cloud, points.cloud);
  // Attributes the file lacks come from the defaults.
  test::write_text(dir_ / "bare.xyz", "1 2 3\n");
  io::PointAttributes defaults;
  defaults.weight = 2.0f;
  defaults.cloud = 4;
  const io::PointCloud bare = io::read_point_file(dir_ / "bare.xyz", defaults);
  ASSERT_EQ(bare.size(), 1u);
  EXPECT_EQ(bare.weight[0], 2.0f);
  EXPECT_EQ(bare.cloud[0], 4);
}

TEST(MeshData, ForgedCacheDataIsRefused) {
  // A cache entry with a correct checksum around a face that refers to a missing vertex was
  // accepted, and the nodes downstream would have read past the vertex array.
  io::Mesh mesh;
  mesh.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  mesh.triangles = {{0, 1, 2}};
  auto refused = [](const io::Mesh& forged) {
    std::stringstream bytes;
    io::write_mesh_binary(forged, bytes);
    try {
      io::read_mesh_binary(bytes);
    } catch (const RuntimeError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(refused(mesh), "(no error)");
  io::Mesh forged = mesh;
  forged.triangles[0][2] = 3;
  EXPECT_NE(refused(forged).find("a face refers to a missing vertex"), std::string::npos);
  forged = mesh;
  forged.normals = {Vec3f(0, 0, 1)};
  EXPECT_NE(refused(forged).find("do not match its vertices"), std::string::npos);
  forged = mesh;
  forged.positions[1].x = std::numeric_limits<float>::infinity();
  EXPECT_NE(refused(forged).find("non-finite"), std::string::npos);
}
