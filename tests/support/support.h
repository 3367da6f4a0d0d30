// Helpers shared by the tests: a scratch folder, running the scatree binary, and small mesh
// readers written here independently of the CGAL code under test.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace scatree::test {

// A fresh folder under the system temp dir, removed after the test.
class ScratchTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  std::filesystem::path dir_;
};

void write_text(const std::filesystem::path& path, const std::string& text);
// How much longer than in a Release build a bound on a promise's latency (Ctrl-C stops within N s,
// a hostile file is refused within N s) may take: $SCATREE_TEST_TIME_SCALE, which the sanitizer
// run sets (ASan at -O1 runs several times slower); 1 otherwise.
double time_scale();
std::string read_text(const std::filesystem::path& path);

struct Result {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs build/scatree with `args` (no shell), capturing stdout and stderr.
Result run_scatree(const std::vector<std::string>& args);

// Starts build/scatree in the background; returns its pid. Output goes to the given files.
int spawn_scatree(const std::vector<std::string>& args, const std::filesystem::path& out,
                  const std::filesystem::path& err);
// Waits for the pid; returns the exit code (128 + signal for a signal death).
int wait_for(int pid);

struct SimpleMesh {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<long, 3>> triangles;
};
// Minimal readers for what scatree writes: OBJ "v"/"f" lines, binary little-endian PLY with a
// float vertex element and a face list, binary STL.
SimpleMesh read_obj(const std::filesystem::path& path);
SimpleMesh read_binary_ply(const std::filesystem::path& path);
// STL holds triangle corners only: positions are per corner, three a face.
SimpleMesh read_binary_stl(const std::filesystem::path& path);

// Files in `dir` whose names contain ".scatree-tmp-" (scatree's temporary files).
std::vector<std::string> temporary_files(const std::filesystem::path& dir);

}  // namespace scatree::test
