// Skeleton -> level set (issue 5): scatree's round-cone voxelizer against OpenVDB 10's own route,
// spheres stamped along every segment with tools::ParticlesToLevelSet, on the same tree (the 2k
// ball workload, 7.7k nodes, pipe radii with tip 0.002 and exponent 2.5) at voxel 0.00125.
//   bench_tubes                     timings (Google Benchmark)
//   bench_tubes --peak=scatree|openvdb   one run, peak memory
//   bench_tubes --quality           active voxels, faces, watertightness and accuracy of both
//   bench_tubes --budget            the voxel budget's bound against the active voxels, fillet off and on
//   bench_tubes --budget=hero       the same on the hero tree (issue 18): bench_growth's 1M-point
//                                   workload, pipe_radii tip 0.002 (exponent 2.4), vdb_from_skeleton's
//                                   defaults (voxel the thinnest radius / 1.6, fillet the thinnest
//                                   radius); minutes and several GB
#include <benchmark/benchmark.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/ParticlesToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "core/random.h"
#include "meshing/cleanup.h"
#include "meshing/mesh_checks.h"
#include "sca/growth.h"
#include "support/mesh_metrics.h"
#include "tubes/tubes.h"
#include "volume/level_set_grid.h"
#include "volume/level_set_to_mesh.h"
#include "support/ball_points.h"
#include "support/grow_from.h"

using namespace scatree;

namespace {

constexpr double kVoxel = 0.00125;

const skeleton::Skeleton& tree() {
  static const skeleton::Skeleton s = [] {
    const io::PointCloud points = test::ball_points(2000, Vec3d(0, 0, 1.5), 1.0, 1, 0.3f, 0.04f);
    sca::GrowthSettings settings;
    settings.segment_length = 0.02;
    skeleton::PipeSettings pipe;
    pipe.tip_radius = 0.002;
    pipe.exponent = 2.5;
    return skeleton::pipe_radii(test::grow_from(points, Vec3d(0, 0, 0.4), settings), pipe);
  }();
  return s;
}

volume::LevelSet scatree_route(double fillet, int half_width = 3) {
  tubes::TubeSettings settings;
  settings.grid.voxel_size = kVoxel;
  settings.grid.half_width = half_width;
  settings.fillet = fillet;
  return tubes::skeleton_to_level_set(tree(), settings);
}

// Spheres one voxel apart along every segment, radii interpolated.
struct Spheres {
  using PosType = openvdb::Vec3R;
  std::vector<openvdb::Vec3R> position;
  std::vector<double> radius;
  std::size_t size() const { return position.size(); }
  void getPos(std::size_t n, openvdb::Vec3R& p) const { p = position[n]; }
  void getPosRad(std::size_t n, openvdb::Vec3R& p, openvdb::Real& r) const { p = position[n], r = radius[n]; }
};

openvdb::FloatGrid::Ptr openvdb_route() {
  openvdb::initialize();
  const skeleton::Skeleton& s = tree();
  Spheres spheres;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.parent[i] < 0) continue;
    const Vec3d a = s.positions[static_cast<std::size_t>(s.parent[i])], b = s.positions[i];
    const double ra = s.radius[static_cast<std::size_t>(s.parent[i])], rb = s.radius[i];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).length() / kVoxel)));
    for (int k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      const Vec3d p = a + (b - a) * t;
      spheres.position.emplace_back(p.x, p.y, p.z);
      spheres.radius.push_back(ra + (rb - ra) * t);
    }
  }
  auto grid = openvdb::createLevelSet<openvdb::FloatGrid>(kVoxel, 3.0);
  openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid> raster(*grid);
  raster.setRmin(1.0);
  raster.rasterizeSpheres(spheres);
  raster.finalize(true);
  return grid;
}

void BM_ScatreeTubes(benchmark::State& state) {
  tree();
  for (auto _ : state) benchmark::DoNotOptimize(scatree_route(0.0));
  state.counters["nodes"] = static_cast<double>(tree().size());
}

void BM_ScatreeTubesFillet(benchmark::State& state) {
  tree();
  for (auto _ : state) benchmark::DoNotOptimize(scatree_route(0.002));
}

// Half width 2 (vdb_from_skeleton's half_width), for a level set that is only meshed: the
// isosurface and its normals need one voxel either side of it.
void BM_ScatreeTubesHalfWidth2(benchmark::State& state) {
  tree();
  for (auto _ : state) benchmark::DoNotOptimize(scatree_route(state.range(0) * 0.001, 2));
}

void BM_OpenVdbParticlesToLevelSet(benchmark::State& state) {
  tree();
  for (auto _ : state) benchmark::DoNotOptimize(openvdb_route());
}

double peak_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

void quality(const char* name, const io::Mesh& mesh, std::uint64_t active) {
  const meshing::MeshReport r = meshing::check_mesh(mesh, false);
  // Accuracy against the exact union of round cones, over every 50th vertex.
  std::vector<double> error;
  const skeleton::Skeleton& s = tree();
  for (std::size_t v = 0; v < mesh.positions.size(); v += 50) {
    double d = 1e300;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.parent[i] < 0) continue;
      const std::size_t p = static_cast<std::size_t>(s.parent[i]);
      d = std::min(d, tubes::round_cone_distance(Vec3d(mesh.positions[v]), s.positions[p], s.positions[i], s.radius[p], s.radius[i]));
    }
    error.push_back(std::fabs(d) / kVoxel);
  }
  std::sort(error.begin(), error.end());
  std::printf("%-26s active_voxels=%llu faces=%zu pieces=%zu boundary_edges=%zu non_manifold_edges=%zu "
              "volume=%s p99_error_voxels=%.3f sharp_edges=%.2f%%\n",
              name, static_cast<unsigned long long>(active), mesh.triangles.size(), r.components, r.boundary_edges,
              r.non_manifold_edges, r.volume > 0 ? "outward" : "inward", error[error.size() * 99 / 100],
              100.0 * test::sharp_edge_fraction(mesh, 40.0));
}

// bench_growth's 1M workload with pipe_radii's default exponent.
skeleton::Skeleton hero_tree() {
  const io::PointCloud points = test::ball_points(1'000'000, Vec3d(0, 0, 1.5), 1.0, 1, 0.1f, 0.02f);
  sca::GrowthSettings settings;
  settings.segment_length = 0.01;
  settings.influence_radius = 0.1;
  settings.kill_distance = 0.02;
  settings.max_iterations = 100000;
  skeleton::PipeSettings pipe;
  pipe.tip_radius = 0.002;
  return skeleton::pipe_radii(test::grow_from(points, Vec3d(0, 0, 0.45), settings), pipe);
}

void budget(const skeleton::Skeleton& s, double voxel, double fillet) {
  tubes::TubeSettings settings;
  settings.grid.voxel_size = voxel;
  settings.grid.max_voxels = 20'000'000'000ULL;
  settings.fillet = fillet;
  tubes::TubeReport report;
  const auto start = std::chrono::steady_clock::now();
  const volume::LevelSet level_set = tubes::skeleton_to_level_set(s, settings, &report);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double active = static_cast<double>(level_set.active_voxels());
  std::printf("nodes=%zu voxel=%g fillet=%g bound=%.0f active_voxels=%.0f bound/active=%.3f level_set_s=%.1f peak_memory_mb=%.0f\n",
              s.size(), report.voxel_size, fillet, report.voxel_bound, active, report.voxel_bound / active, seconds, peak_mb());
}

}  // namespace

BENCHMARK(BM_ScatreeTubes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ScatreeTubesFillet)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ScatreeTubesHalfWidth2)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OpenVdbParticlesToLevelSet)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--peak=scatree") == 0) {
      tree();
      const double before = peak_mb();
      scatree_route(0.0);
      std::printf("BM_ScatreeTubes peak_memory_mb=%.0f (growth before it: %.0f)\n", peak_mb(), before);
      return 0;
    }
    if (std::strcmp(argv[i], "--peak=openvdb") == 0) {
      tree();
      const double before = peak_mb();
      openvdb_route();
      std::printf("BM_OpenVdbParticlesToLevelSet peak_memory_mb=%.0f (growth before it: %.0f)\n", peak_mb(), before);
      return 0;
    }
    if (std::strcmp(argv[i], "--budget") == 0) {
      for (double fillet : {0.0, 0.002}) budget(tree(), kVoxel, fillet);
      return 0;
    }
    if (std::strcmp(argv[i], "--budget=hero") == 0) {
      const skeleton::Skeleton s = hero_tree();
      const float thinnest = *std::min_element(s.radius.begin(), s.radius.end());
      budget(s, 0.0, thinnest);  // voxel 0: automatic
      return 0;
    }
    if (std::strcmp(argv[i], "--quality") == 0) {
      // scatree as convert_vdb meshes by default (relax 2, clean-up); OpenVDB's route as it comes.
      for (double adaptivity : {0.0, 0.2}) {
        volume::MeshingSettings meshing;
        meshing.adaptivity = adaptivity;
        const std::string label = " adaptivity " + std::to_string(adaptivity).substr(0, 3);
        const openvdb::FloatGrid::Ptr theirs = openvdb_route();
        quality(("openvdb" + label).c_str(), volume::level_set_to_mesh(volume::wrap(theirs), meshing), theirs->activeVoxelCount());
        meshing.relax = 2;
        for (double fillet : {0.0, 0.002}) {
          const volume::LevelSet ours = scatree_route(fillet);
          io::Mesh mesh = volume::level_set_to_mesh(ours, meshing);
          meshing::clean_up(mesh, 16);
          quality(("scatree" + label + (fillet > 0 ? " fillet" : "")).c_str(), mesh, ours.active_voxels());
        }
      }
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
