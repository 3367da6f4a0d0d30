// Attraction-volume workloads (issue 3): a 200k-triangle noisy torus knot to a level set about
// 256 voxels across, then 1M points scattered in it; and the knot as an open scan, with four large
// holes for the winding number to settle (issue 17.5), with the settling alone. Run through
// tools/bench.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include "meshing/soup_repair.h"
#include "sampling/scatter.h"
#include "volume/mesh_to_volume.h"
#include "volume/winding.h"

using namespace scatree;

namespace {

// A (2,3) torus knot swept by a tube, 1000 x 100 quads (200k triangles), with a deterministic
// bumpy displacement so that nothing lines up with the grid.
io::Mesh torus_knot() {
  const int along = 1000, around = 100;
  const double tube = 0.45;
  auto curve = [](double t) {
    const double r = 2 + std::cos(3 * t);
    return Vec3d(r * std::cos(2 * t), std::sin(3 * t), r * std::sin(2 * t));
  };
  io::Mesh mesh;
  for (int i = 0; i < along; ++i) {
    const double t = 2 * M_PI * i / along;
    const Vec3d c = curve(t);
    const Vec3d tangent = (curve(t + 1e-4) - curve(t - 1e-4)).normalized();
    Vec3d normal = (tangent % Vec3d(0, 1, 0)).normalized();
    const Vec3d binormal = (tangent % normal).normalized();
    normal = (binormal % tangent).normalized();
    for (int j = 0; j < around; ++j) {
      const double a = 2 * M_PI * j / around;
      const double bump = 1 + 0.08 * std::sin(7 * a + 13 * t) * std::cos(5 * a - 11 * t);
      const Vec3d p = c + (normal * std::cos(a) + binormal * std::sin(a)) * (tube * bump);
      mesh.positions.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
    }
  }
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>(((i + along) % along) * around + (j + around) % around); };
  for (int i = 0; i < along; ++i) {
    for (int j = 0; j < around; ++j) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      mesh.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

const io::Mesh& knot() {
  static const io::Mesh mesh = torus_knot();
  return mesh;
}

// The knot without four patches of 80 x 40 quads (6.4% of its surface), spread along it.
const io::Mesh& holed_knot() {
  static const io::Mesh mesh = [] {
    io::Mesh holed = knot();
    holed.triangles.clear();
    const int around = 100;
    for (std::size_t f = 0; f < knot().triangles.size(); ++f) {
      const int quad = static_cast<int>(f / 2), i = quad / around, j = quad % around;
      bool hole = false;
      for (int h = 0; h < 4; ++h) hole = hole || (i >= 60 + 250 * h && i < 140 + 250 * h && j >= 25 * h && j < 25 * h + 40);
      if (!hole) holed.triangles.push_back(knot().triangles[f]);
    }
    return holed;
  }();
  return mesh;
}

volume::MeshToVolumeSettings settings() {
  volume::MeshToVolumeSettings s;
  s.grid.voxel_size = 6.9 / 256;  // the knot is about 6.9 units across
  s.grid.half_width = 3;
  return s;
}

const volume::LevelSet& knot_level_set() {
  static const volume::LevelSet level_set = volume::mesh_to_level_set(knot(), settings());
  return level_set;
}

void BM_Voxelize200kTriangles(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(volume::mesh_to_level_set(knot(), settings()));
  state.counters["triangles"] = static_cast<double>(knot().triangles.size());
  state.counters["active_voxels"] = static_cast<double>(knot_level_set().active_voxels());
}

// Argument 1: disputed voxels settled by the winding number; 0: the votes' majority (for the ratio).
void BM_Voxelize200kTrianglesWithHoles(benchmark::State& state) {
  volume::MeshToVolumeSettings s = settings();
  s.winding_number_settles_disputes = state.range(0) != 0;
  volume::MeshToVolumeReport report;
  for (auto _ : state) benchmark::DoNotOptimize(volume::mesh_to_level_set(holed_knot(), s, &report));
  state.counters["triangles"] = static_cast<double>(holed_knot().triangles.size());
  state.counters["ambiguous_voxels"] = static_cast<double>(report.ambiguous_voxels);
}

// The winding number's share of the above: settling the holed knot's disputed voxels, from votes
// taken once.
void BM_VoxelizeSettleDisputes(benchmark::State& state) {
  const volume::MeshToVolumeSettings s = settings();
  const io::Mesh& mesh = holed_knot();
  Vec3d lo(mesh.positions.front()), hi(lo);
  for (const Vec3f& p : mesh.positions) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min<double>(lo[a], p[a]);
      hi[a] = std::max<double>(hi[a], p[a]);
    }
  }
  volume::VoxelBox box;
  for (int a = 0; a < 3; ++a) {
    box.origin[a] = static_cast<std::int64_t>(std::floor(lo[a] / s.grid.voxel_size)) - s.grid.half_width - 2;
    box.size[a] = static_cast<std::int64_t>(std::ceil(hi[a] / s.grid.voxel_size)) + s.grid.half_width + 2 - box.origin[a] + 1;
  }
  const volume::InsideVotes votes = volume::vote_inside(mesh, s.grid.voxel_size, box);
  std::uint64_t settled = 0;
  for (auto _ : state) {
    volume::InsideVotes copy = votes;
    settled = volume::settle_ambiguous_votes(mesh, s.grid.voxel_size, copy);
    benchmark::DoNotOptimize(copy.votes.data());
  }
  state.counters["ambiguous_voxels"] = static_cast<double>(settled);
}

void BM_RepairSoup200kTriangles(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(meshing::repair_soup(knot()));
}

void BM_Scatter1MPoints(benchmark::State& state) {
  sampling::ScatterSettings s;
  s.count = 1'000'000;
  const volume::LevelSet& level_set = knot_level_set();
  for (auto _ : state) benchmark::DoNotOptimize(sampling::scatter(level_set, s, 7));
  state.counters["points"] = 1e6;
}

}  // namespace

// CPU is that of every thread, for a machine shared with other work.
BENCHMARK(BM_Voxelize200kTriangles)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_Voxelize200kTrianglesWithHoles)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_VoxelizeSettleDisputes)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_RepairSoup200kTriangles)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Scatter1MPoints)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
