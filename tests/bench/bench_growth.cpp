// Growth workloads (issue 4): uniform points in a unit ball at (0, 0, 1.5), trunk off, no bias.
// 2k, 10k and 50k points use D 0.02, kill distance 0.04, influence radius 0.3, root (0, 0, 0.4);
// 1M points use D 0.01, kill distance 0.02, influence radius 0.1, root (0, 0, 0.45).
// `bench_growth --peak=POINTS` grows one workload once and prints its peak memory.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "core/random.h"
#include "sca/growth.h"
#include "support/ball_points.h"

using namespace scatree;

namespace {

struct Workload {
  io::PointCloud points;
  sca::GrowthInput input;
  sca::GrowthSettings settings;
};

Workload workload(std::size_t n) {
  Workload w;
  const bool large = n >= 1'000'000;
  const float influence = large ? 0.1f : 0.3f, kill = large ? 0.02f : 0.04f;
  w.points = test::ball_points(n, Vec3d(0, 0, 1.5), 1.0, 1, influence, kill);
  w.input.roots = {Vec3d(0, 0, large ? 0.45 : 0.4)};
  w.settings.segment_length = large ? 0.01 : 0.02;
  w.settings.influence_radius = influence;
  w.settings.kill_distance = kill;
  w.settings.max_iterations = 100000;
  return w;
}

void BM_Grow(benchmark::State& state) {
  Workload w = workload(static_cast<std::size_t>(state.range(0)));
  w.input.points = &w.points;
  skeleton::Skeleton tree;
  for (auto _ : state) tree = sca::grow(w.input, w.settings);
  state.counters["nodes"] = static_cast<double>(tree.size());
  state.counters["iterations"] = tree.iterations;
}

}  // namespace

BENCHMARK(BM_Grow)->Arg(2000)->Arg(10000)->Arg(50000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--peak=", 7) == 0) {
      Workload w = workload(std::stoul(argv[i] + 7));
      w.input.points = &w.points;
      const skeleton::Skeleton tree = sca::grow(w.input, w.settings);
      rusage usage{};
      getrusage(RUSAGE_SELF, &usage);
      std::printf("BM_Grow/%s peak_memory_mb=%.0f nodes=%zu\n", argv[i] + 7, usage.ru_maxrss / 1024.0, tree.size());
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
