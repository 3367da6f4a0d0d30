// Preview render (issue 6): a 512x512 Embree preview of a grown tree of about 80k nodes (the
// target names 50k; this is harder).
#include <benchmark/benchmark.h>

#include "core/random.h"
#include "render/preview.h"
#include "sca/growth.h"
#include "support/ball_points.h"
#include "support/grow_from.h"

using namespace scatree;

namespace {

const skeleton::Skeleton& tree() {
  static const skeleton::Skeleton s = [] {
    const io::PointCloud points = test::ball_points(25000, Vec3d(0, 1.5, 0), 1.0, 3, 0.2f, 0.02f);
    sca::GrowthSettings settings;
    settings.segment_length = 0.01;
    settings.trunk = true;
    skeleton::PipeSettings pipe;
    pipe.tip_radius = 0.002;
    return skeleton::pipe_radii(test::grow_from(points, Vec3d(0, 0, 0), settings), pipe);
  }();
  return s;
}

void BM_Preview512(benchmark::State& state) {
  const skeleton::Skeleton& s = tree();
  render::PreviewSettings settings;
  Vec3d centre;
  double radius;
  render::skeleton_bounds(s, nullptr, centre, radius);
  settings.camera = render::orbit_camera(render::Orbit{}, centre, radius, 1, 1, 24, 512, 512);
  for (auto _ : state) benchmark::DoNotOptimize(render::render_preview(s, nullptr, settings));
  state.counters["nodes"] = static_cast<double>(s.size());
}

}  // namespace

BENCHMARK(BM_Preview512)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
