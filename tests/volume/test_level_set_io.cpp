// The cache's level-set form: lossless (the grid read back writes the same .vdb bytes), and
// bounded (no prefix or damaged copy of an entry crashes, hangs or allocates past its size).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>

#include "core/error.h"
#include "volume/operations.h"
#include "volume/primitives.h"
#include "volume/vdb_file.h"

using namespace scatree;

namespace {

std::string saved(const volume::LevelSet& level_set) {
  std::ostringstream out;
  level_set.save(out);
  return out.str();
}

volume::LevelSet loaded(const std::string& bytes) {
  std::istringstream in(bytes);
  return volume::LevelSet::load(in);
}

std::string vdb_bytes(const volume::LevelSet& level_set, const std::string& name) {
  const auto path = std::filesystem::path(::testing::TempDir()) / (name + ".vdb");
  volume::write_vdb_file(path, {{"surface", level_set, false}}, {});
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(path);
  return bytes;
}

// A grid with interior tiles at the leaf and the 128^3 level, an offset transform and a hole.
volume::LevelSet sample_grid() {
  volume::GridSpec spec;
  spec.voxel_size = 0.02;
  spec.half_width = 3;
  const auto big = volume::make_sphere({0.3, -0.2, 0.1}, 1.6, spec);
  const auto hole = volume::make_box({1.2, 0, 0}, {0.8, 0.8, 0.8}, spec);
  return volume::combine({big, hole}, volume::CsgOperation::kSubtract);
}

}  // namespace

TEST(LevelSetCache, ReadBackWritesTheSameVdbBytes) {
  const volume::LevelSet original = sample_grid();
  const std::string bytes = saved(original);
  const volume::LevelSet copy = loaded(bytes);
  EXPECT_EQ(copy.active_voxels(), original.active_voxels());
  EXPECT_DOUBLE_EQ(copy.voxel_size(), original.voxel_size());
  EXPECT_DOUBLE_EQ(copy.half_width(), original.half_width());
  // Deep inside (an interior tile), on the surface band and far outside.
  for (const Vec3d& p : {Vec3d(0.3, -0.2, 0.1), Vec3d(-1.2, -0.2, 0.1), Vec3d(1.9, -0.2, 0.1), Vec3d(5, 5, 5)}) {
    EXPECT_EQ(volume::sample_distance(copy, p), volume::sample_distance(original, p));
  }
  EXPECT_LT(volume::sample_distance(copy, {0.3, -0.2, 0.1}), 0.0);  // the inside keeps its sign
  EXPECT_EQ(saved(copy), bytes);
  EXPECT_EQ(vdb_bytes(copy, "copy"), vdb_bytes(original, "original"));
}

TEST(LevelSetCache, EveryPrefixAndDamagedCopyIsRefusedOrReadWhole) {
  volume::GridSpec spec;
  spec.voxel_size = 0.1;
  spec.half_width = 2;
  const std::string bytes = saved(volume::make_sphere({0, 0, 0}, 0.5, spec));
  for (std::size_t n = 0; n < bytes.size(); n += 1 + n / 64) {
    EXPECT_THROW(loaded(bytes.substr(0, n)), RuntimeError) << "prefix of " << n << " bytes";
  }
  std::mt19937 random(7);
  int refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string damaged = bytes;
    const int flips = 1 + trial % 4;
    for (int f = 0; f < flips; ++f) {
      damaged[random() % damaged.size()] = static_cast<char>(random());
    }
    try {
      const volume::LevelSet copy = loaded(damaged);
      (void)copy.active_voxels();
      (void)copy.bounds();
    } catch (const RuntimeError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
  // Counts far beyond the bytes that follow are refused before anything is allocated.
  for (std::size_t at = 8; at + 8 <= bytes.size(); ++at) {
    std::string copy = bytes;
    const std::uint64_t huge = 1ULL << 60;
    copy.replace(at, 8, reinterpret_cast<const char*>(&huge), 8);
    try {
      loaded(copy);
    } catch (const RuntimeError&) {
    }
  }
}
