// Trees that move (issue 15): wind on a grown skeleton of about 50k nodes (target: <= 20 ms a
// frame), and mesh_deform of a 1M-vertex bark-like mesh on it (target: <= 100 ms a frame: binding
// once per run, which the node keeps, and posing, every frame).
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/random.h"
#include "meshing/deform.h"
#include "sca/growth.h"
#include "skeleton/wind.h"
#include "support/ball_points.h"
#include "support/grow_from.h"

using namespace scatree;

namespace {

const skeleton::Skeleton& tree() {
  static const skeleton::Skeleton s = [] {
    const io::PointCloud points = test::ball_points(20000, Vec3d(0, 1.5, 0), 1.0, 3, 0.2f, 0.02f, 0.5f);
    sca::GrowthSettings settings;
    settings.segment_length = 0.0125;
    settings.trunk = true;
    skeleton::PipeSettings pipe;
    pipe.tip_radius = 0.002;
    return skeleton::pipe_radii(test::grow_from(points, Vec3d(0, 0, 0), settings), pipe);
  }();
  return s;
}

// Two rings of ten vertices on the tapered surface of every segment: about 1M vertices for the tree.
const io::Mesh& bark() {
  static const io::Mesh mesh = [] {
    const skeleton::Skeleton& s = tree();
    io::Mesh m;
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (s.parent[j] < 0) continue;
      const Vec3d a = s.positions[static_cast<std::size_t>(s.parent[j])], b = s.positions[j];
      const Vec3d d = (b - a).normalized();
      const Vec3d e1 = (d % (std::fabs(d.x) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0))).normalized(), e2 = d % e1;
      const auto first = static_cast<std::uint32_t>(m.positions.size());
      for (double t : {0.25, 0.75}) {
        const double r = s.radius[static_cast<std::size_t>(s.parent[j])] * (1 - t) + s.radius[j] * t;
        for (int k = 0; k < 10; ++k) {
          const Vec3d radial = e1 * std::cos(2 * kPi * k / 10) + e2 * std::sin(2 * kPi * k / 10);
          m.positions.emplace_back(a + (b - a) * t + radial * r);
          m.normals.emplace_back(radial);
          m.uvs.emplace_back(static_cast<float>(k / 10.0), static_cast<float>(t));
        }
      }
      for (std::uint32_t k = 0; k < 10; ++k) {
        const std::uint32_t a0 = first + k, a1 = first + (k + 1) % 10;
        m.triangles.push_back({a0, a1, a1 + 10});
        m.triangles.push_back({a0, a1 + 10, a0 + 10});
      }
    }
    return m;
  }();
  return mesh;
}

void BM_Wind(benchmark::State& state) {
  const skeleton::Skeleton& s = tree();
  skeleton::WindSettings settings;
  int frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(skeleton::wind(s, settings, ++frame / 24.0));
  state.counters["nodes"] = static_cast<double>(s.size());
  state.counters["leaves"] = static_cast<double>(s.leaves.size());
}

void BM_MeshDeformBind(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(meshing::bind_mesh(tree(), bark()));
  state.counters["vertices"] = static_cast<double>(bark().positions.size());
}

void BM_MeshDeformPose(benchmark::State& state) {
  const meshing::MeshBinding binding = meshing::bind_mesh(tree(), bark());
  const skeleton::Skeleton posed = skeleton::wind(tree(), skeleton::WindSettings{}, 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(meshing::deform_mesh(bark(), binding, tree(), posed));
  state.counters["vertices"] = static_cast<double>(bark().positions.size());
}

}  // namespace

BENCHMARK(BM_Wind)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshDeformBind)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshDeformPose)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
